//! Floating-point operations of a kernel, counted from its WGSL as naga
//! reads it: what a roofline needs, for the rollout kernel specialised to a
//! model (one physics step) and for the peak kernel (`shaders/peak.wgsl`).
//!
//! The rule, per component of a float scalar, vector or matrix: `+ − × ÷`
//! count 1; `fma` 2; `sqrt`, `inverseSqrt`, the trigonometric, exponential
//! and logarithmic functions, `abs`, `min`, `max`, `clamp`, `floor`, `ceil`,
//! `round`, `sign` 1; `mix` 3; `dot` of n components 2n − 1; `cross` 9;
//! `length` 2n; `distance` 3n; `normalize` 3n + 1; a matrix times a vector or
//! a matrix the multiply-adds it implies. Integer arithmetic, comparisons,
//! negation, selects, conversions, loads and stores count nothing. A call
//! counts its callee's operations; an `if` its costlier side (the work of a
//! lane that takes it; lanes that part run both, which this does not count);
//! a `for` loop over a constant range its body times the trip count, a
//! `loop { …; break; }` its body once; the least takes a loop's first early
//! `if … { break; }` (the contacts' loop over the pairs near: none), the
//! most none. A loop whose trip count cannot be read from the code is
//! counted once and reported in [`Flops::unresolved_loops`].

use std::collections::HashMap;

use naga::{
    BinaryOperator, Block, Expression, Function, Handle, Literal, MathFunction, Module, ScalarKind,
    Statement, TypeInner,
};

use crate::error::Error;

/// Operations counted in a function (with its callees).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Flops {
    /// Floating-point operations.
    pub flops: u64,
    /// Loops whose trip count could not be read (each counted once).
    pub unresolved_loops: u32,
}

impl std::ops::Add for Flops {
    type Output = Flops;
    fn add(self, o: Flops) -> Flops {
        Flops {
            flops: self.flops + o.flops,
            unresolved_loops: self.unresolved_loops + o.unresolved_loops,
        }
    }
}

impl Flops {
    fn times(self, n: u64) -> Flops {
        Flops {
            flops: self.flops * n,
            ..self
        }
    }
}

/// Which way data-dependent code is counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Bound {
    /// Every `if` on its costlier side, every early `break` not taken: the
    /// most a lane can do.
    Most,
    /// Every `if` on its cheaper side, and in a loop the first early
    /// `break` taken: the least (for the contacts: every pair left at its
    /// bound, as when nothing is near).
    Least,
}

/// Counts the operations of the functions of one WGSL module.
pub struct Counter<'m> {
    module: &'m Module,
    info: &'m naga::valid::ModuleInfo,
    bound: Bound,
    memo: HashMap<Handle<Function>, Flops>,
}

impl<'m> Counter<'m> {
    /// A counter over `module` as naga validated it, of the most a lane does.
    pub fn new(module: &'m Module, info: &'m naga::valid::ModuleInfo) -> Counter<'m> {
        Self::with_bound(module, info, Bound::Most)
    }

    /// A counter of the most or the least a lane does.
    pub fn with_bound(
        module: &'m Module,
        info: &'m naga::valid::ModuleInfo,
        bound: Bound,
    ) -> Counter<'m> {
        Counter {
            module,
            info,
            bound,
            memo: HashMap::new(),
        }
    }

    /// The operations of the function called `name` (with its callees), or
    /// of the entry point called so.
    pub fn function(&mut self, name: &str) -> Result<Flops, Error> {
        if let Some((h, _)) = self
            .module
            .functions
            .iter()
            .find(|(_, f)| f.name.as_deref() == Some(name))
        {
            return Ok(self.of(h));
        }
        let (i, entry) = self
            .module
            .entry_points
            .iter()
            .enumerate()
            .find(|(_, e)| e.name == name)
            .ok_or_else(|| Error::Gpu(format!("no function {name} in the kernel")))?;
        let fi = self.info.get_entry_point(i);
        Ok(self.block(&entry.function, fi, &entry.function.body))
    }

    fn of(&mut self, h: Handle<Function>) -> Flops {
        if let Some(&f) = self.memo.get(&h) {
            return f;
        }
        let f = &self.module.functions[h];
        let count = self.block(f, &self.info[h], &f.body);
        self.memo.insert(h, count);
        count
    }

    fn block(&mut self, f: &Function, fi: &naga::valid::FunctionInfo, block: &Block) -> Flops {
        let mut total = Flops::default();
        for statement in block.iter() {
            total = total + self.statement(f, fi, statement);
        }
        total
    }

    fn statement(&mut self, f: &Function, fi: &naga::valid::FunctionInfo, s: &Statement) -> Flops {
        match s {
            Statement::Emit(range) => Flops {
                flops: range.clone().map(|e| self.expression(f, fi, e)).sum(),
                unresolved_loops: 0,
            },
            Statement::Block(b) => self.block(f, fi, b),
            Statement::If { accept, reject, .. } => {
                let (a, r) = (self.block(f, fi, accept), self.block(f, fi, reject));
                let most = self.bound == Bound::Most;
                let side = if (a.flops >= r.flops) == most { a } else { r };
                Flops {
                    unresolved_loops: a.unresolved_loops + r.unresolved_loops,
                    ..side
                }
            }
            Statement::Switch { cases, .. } => cases
                .iter()
                .map(|c| self.block(f, fi, &c.body))
                .max_by_key(|c| c.flops)
                .unwrap_or_default(),
            Statement::Loop {
                body, continuing, ..
            } => {
                if self.bound == Bound::Least {
                    if let Some(least) = self.until_early_break(f, fi, body) {
                        return least;
                    }
                }
                let once = self.block(f, fi, body) + self.block(f, fi, continuing);
                match trip_count(self.module, f, body, continuing) {
                    Some(n) => once.times(n),
                    None => Flops {
                        unresolved_loops: once.unresolved_loops + 1,
                        ..once
                    },
                }
            }
            Statement::Call { function, .. } => self.of(*function),
            _ => Flops::default(),
        }
    }

    /// A loop's body up to its first `if … { break; }` after the exit test
    /// of a `for` (taken: the loop's least), or `None` when it has none.
    fn until_early_break(
        &mut self,
        f: &Function,
        fi: &naga::valid::FunctionInfo,
        body: &Block,
    ) -> Option<Flops> {
        let only_break =
            |b: &Block| b.len() == 1 && matches!(b.iter().next(), Some(Statement::Break));
        // naga puts a `for`'s own body in a block after the exit test.
        fn flatten<'b>(block: &'b Block, out: &mut Vec<&'b Statement>) {
            for s in block.iter() {
                match s {
                    Statement::Block(inner) => flatten(inner, out),
                    _ => out.push(s),
                }
            }
        }
        let mut statements = Vec::new();
        flatten(body, &mut statements);
        let mut total = Flops::default();
        let mut exit_test_seen = false;
        for s in statements {
            if let Statement::If { accept, reject, .. } = s {
                // A `for`'s exit test, `if (i < n) {} else { break; }`, first.
                let exit_test = accept.is_empty() && only_break(reject);
                if exit_test && !exit_test_seen && total.flops == 0 {
                    exit_test_seen = true;
                    continue;
                }
                if only_break(accept) || only_break(reject) {
                    return Some(total);
                }
            }
            total = total + self.statement(f, fi, s);
        }
        None
    }

    /// The float type of expression `e`: (components, rows when a matrix).
    fn shape(&self, fi: &naga::valid::FunctionInfo, e: Handle<Expression>) -> Option<(u64, u64)> {
        match *fi[e].ty.inner_with(&self.module.types) {
            TypeInner::Scalar(s) if s.kind == ScalarKind::Float => Some((1, 1)),
            TypeInner::Vector { size, scalar } if scalar.kind == ScalarKind::Float => {
                Some((size as u64, 1))
            }
            TypeInner::Matrix { columns, rows, .. } => Some((columns as u64, rows as u64)),
            _ => None,
        }
    }

    fn expression(
        &self,
        f: &Function,
        fi: &naga::valid::FunctionInfo,
        e: Handle<Expression>,
    ) -> u64 {
        let width = |h| self.shape(fi, h).map_or(0, |(c, r)| c * r);
        match f.expressions[e] {
            Expression::Binary { op, left, right } => {
                let Some(result) = self.shape(fi, e) else {
                    return 0;
                };
                match op {
                    BinaryOperator::Add | BinaryOperator::Subtract | BinaryOperator::Divide => {
                        result.0 * result.1
                    }
                    BinaryOperator::Multiply => {
                        let (l, r) = (self.shape(fi, left), self.shape(fi, right));
                        match (l, r) {
                            // A matrix (k columns) on the left of a vector or matrix: each
                            // result component is a k-term dot product.
                            (Some((k, rows)), Some((rc, rr))) if rows > 1 && (rr > 1 || rc > 1) => {
                                let out = if rr > 1 { rc * rows } else { rows };
                                out * (2 * k - 1)
                            }
                            // A vector on the left of a matrix: a dot product per column.
                            (Some((n, 1)), Some((cols, rows))) if rows > 1 && n > 1 => {
                                cols * (2 * rows - 1)
                            }
                            _ => result.0 * result.1,
                        }
                    }
                    _ => 0,
                }
            }
            Expression::Math { fun, arg, .. } => {
                let n = width(arg);
                if n == 0 {
                    return 0;
                }
                match fun {
                    MathFunction::Fma => 2 * n,
                    MathFunction::Mix => 3 * n,
                    MathFunction::Dot => 2 * n - 1,
                    MathFunction::Cross => 9,
                    MathFunction::Length => 2 * n,
                    MathFunction::Distance => 3 * n,
                    MathFunction::Normalize => 3 * n + 1,
                    MathFunction::Abs
                    | MathFunction::Min
                    | MathFunction::Max
                    | MathFunction::Clamp
                    | MathFunction::Saturate
                    | MathFunction::Floor
                    | MathFunction::Ceil
                    | MathFunction::Round
                    | MathFunction::Trunc
                    | MathFunction::Fract
                    | MathFunction::Sign
                    | MathFunction::Sqrt
                    | MathFunction::InverseSqrt
                    | MathFunction::Sin
                    | MathFunction::Cos
                    | MathFunction::Tan
                    | MathFunction::Asin
                    | MathFunction::Acos
                    | MathFunction::Atan
                    | MathFunction::Atan2
                    | MathFunction::Sinh
                    | MathFunction::Cosh
                    | MathFunction::Tanh
                    | MathFunction::Exp
                    | MathFunction::Exp2
                    | MathFunction::Log
                    | MathFunction::Log2
                    | MathFunction::Pow
                    | MathFunction::Step => n,
                    _ => 0,
                }
            }
            _ => 0,
        }
    }
}

/// An integer constant: a literal, or a named constant whose value is one.
fn integer(module: &Module, f: &Function, e: Handle<Expression>) -> Option<i64> {
    let literal = |l: &Literal| match *l {
        Literal::U32(v) => Some(i64::from(v)),
        Literal::I32(v) => Some(i64::from(v)),
        Literal::U64(v) => i64::try_from(v).ok(),
        Literal::I64(v) => Some(v),
        Literal::AbstractInt(v) => Some(v),
        _ => None,
    };
    match &f.expressions[e] {
        Expression::Literal(l) => literal(l),
        Expression::Constant(c) => match &module.global_expressions[module.constants[*c].init] {
            Expression::Literal(l) => literal(l),
            _ => None,
        },
        _ => None,
    }
}

/// The trip count of `for (var i = a; i < b; i++)` (or `<=`, or `i += 1`)
/// with constant `a` and `b`, as naga lowers it: the body starts with
/// `if (i < b) {} else { break; }` and the continuing block adds one to `i`.
fn trip_count(module: &Module, f: &Function, body: &Block, continuing: &Block) -> Option<u64> {
    // `loop { …; break; }`: once (its early `break`s cut it short, which
    // counts as the costlier side of an `if` does).
    if matches!(body.last(), Some(Statement::Break)) {
        return Some(1);
    }
    // The first statement after the emits must be the exit test.
    let Some(Statement::If {
        condition,
        accept,
        reject,
    }) = body.iter().find(|s| !matches!(s, Statement::Emit(_)))
    else {
        return None;
    };
    let breaks = reject.len() == 1 && matches!(reject.iter().next(), Some(Statement::Break));
    if !accept.is_empty() || !breaks {
        return None;
    }
    let condition = *condition;
    let Expression::Binary { op, left, right } = f.expressions[condition] else {
        return None;
    };
    let Expression::Load { pointer } = f.expressions[left] else {
        return None;
    };
    let Expression::LocalVariable(var) = f.expressions[pointer] else {
        return None;
    };
    let end = integer(module, f, right)?;
    let start = integer(module, f, f.local_variables[var].init?)?;
    // The continuing block must step the variable by +1.
    let steps_by_one = continuing.iter().any(|s| match s {
        Statement::Store { pointer: p, value } => {
            matches!(f.expressions[*p], Expression::LocalVariable(v) if v == var)
                && matches!(f.expressions[*value], Expression::Binary { op: BinaryOperator::Add, right: r, .. }
                    if integer(module, f, r) == Some(1))
        }
        _ => false,
    });
    if !steps_by_one {
        return None;
    }
    let n = match op {
        BinaryOperator::Less => end - start,
        BinaryOperator::LessEqual => end - start + 1,
        _ => return None,
    };
    u64::try_from(n.max(0)).ok()
}

/// The functions the rollout kernel calls once per physics step, in order
/// (`contacts` only when the model's contacts are on; `controls` once per
/// control interval, every step at the bench's control skip of 1).
pub const STEP_FUNCTIONS: [&str; 10] = [
    "controls",
    "velocities",
    "bias_forces",
    "mass_matrix",
    "forces",
    "contacts",
    "solve",
    "integrate",
    "kinematics",
    "site_positions",
];

/// One physics step of the rollout kernel specialised to a model.
#[derive(Clone, Debug, PartialEq)]
pub struct StepFlops {
    /// Per function of the step: the least and the most a lane does.
    pub by_function: Vec<(&'static str, Flops, Flops)>,
    /// All of them, the least (contacts: every pair left at its bound).
    pub least: Flops,
    /// All of them, the most (contacts: every pair touching).
    pub most: Flops,
}

/// Counts one physics step of the rollout kernel as it is emitted for
/// `setup`'s model (specialised, its flags written in). The cost's few
/// operations in the kernel's main loop are left out.
pub fn rollout_step(setup: &super::rollout::RolloutSetup) -> Result<StepFlops, Error> {
    let text = super::specialize::specialize(
        &super::shaders::source("rollout")?,
        &setup.gpu_model,
        &setup.sizes,
        &setup.base,
    )?;
    let (module, info) = super::shaders::validate_source("rollout", &text)?;
    let mut least_counter = Counter::with_bound(&module, &info, Bound::Least);
    let mut most_counter = Counter::with_bound(&module, &info, Bound::Most);
    let contacts = setup.base.flags & super::layout::FLAG_CONTACT != 0;
    let mut out = StepFlops {
        by_function: Vec::new(),
        least: Flops::default(),
        most: Flops::default(),
    };
    for name in STEP_FUNCTIONS {
        if name == "contacts" && !contacts {
            continue;
        }
        let (least, most) = (least_counter.function(name)?, most_counter.function(name)?);
        out.least = out.least + least;
        out.most = out.most + most;
        out.by_function.push((name, least, most));
    }
    Ok(out)
}
