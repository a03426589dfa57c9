//! Writing WGSL from Rust: an indenting line writer that closes the braces
//! it opens, and the literals that put the model's f32 numbers into the text
//! exactly. The specialiser's block emitters (`emit.rs`) write through these.

/// WGSL text being written, four spaces of indentation per open block.
#[derive(Debug, Default)]
pub(super) struct Writer {
    text: String,
    depth: usize,
}

impl Writer {
    /// One line of code at the current indentation.
    pub(super) fn line(&mut self, code: impl AsRef<str>) {
        for _ in 0..self.depth {
            self.text.push_str("    ");
        }
        self.text.push_str(code.as_ref());
        self.text.push('\n');
    }

    /// `head {`, then `body` one level in, then `}`.
    pub(super) fn block(&mut self, head: impl AsRef<str>, body: impl FnOnce(&mut Writer)) {
        self.line(format!("{} {{", head.as_ref()));
        self.indented(body);
        self.line("}");
    }

    /// A bare `{ body }`: a scope for one body's or one joint's `let`s.
    pub(super) fn scope(&mut self, body: impl FnOnce(&mut Writer)) {
        self.line("{");
        self.indented(body);
        self.line("}");
    }

    /// `if condition { then } else { otherwise }`, where `otherwise_head`
    /// is what follows `} ` (`else`, or `else if …`).
    pub(super) fn if_else(
        &mut self,
        condition: impl AsRef<str>,
        then: impl FnOnce(&mut Writer),
        otherwise_head: impl AsRef<str>,
        otherwise: impl FnOnce(&mut Writer),
    ) {
        self.line(format!("if {} {{", condition.as_ref()));
        self.indented(then);
        self.line(format!("}} {} {{", otherwise_head.as_ref()));
        self.indented(otherwise);
        self.line("}");
    }

    /// `body` one level further in, with no braces of its own (the arguments
    /// of a call split over lines).
    pub(super) fn indented(&mut self, body: impl FnOnce(&mut Writer)) {
        self.depth += 1;
        body(self);
        self.depth -= 1;
    }

    /// The text written.
    pub(super) fn finish(self) -> String {
        self.text
    }
}

/// A WGSL f32 literal (abstract-float text that rounds to exactly `x`).
pub(super) fn f(x: f32) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// A `vec3<f32>` literal of `v`'s xyz.
pub(super) fn v3(v: [f32; 4]) -> String {
    format!("vec3<f32>({}, {}, {})", f(v[0]), f(v[1]), f(v[2]))
}

/// A `vec4<f32>` literal of `v`.
pub(super) fn v4(v: [f32; 4]) -> String {
    format!(
        "vec4<f32>({}, {}, {}, {})",
        f(v[0]),
        f(v[1]),
        f(v[2]),
        f(v[3])
    )
}

/// A `mat3x3<f32>` literal with columns `a`, `b`, `c` (their xyz).
pub(super) fn m3(a: [f32; 4], b: [f32; 4], c: [f32; 4]) -> String {
    format!("mat3x3<f32>({}, {}, {})", v3(a), v3(b), v3(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_round_trip_exactly() {
        for x in [0.1f32, -2.5, 1e-7, 3.0e8, 0.0, -0.0, 1.0 / 3.0] {
            let text = f(x);
            assert_eq!(text.parse::<f32>().ok(), Some(x), "{text}");
            assert!(
                text.contains('.') || text.contains('e'),
                "{text} must read as a float in WGSL"
            );
        }
    }

    #[test]
    fn blocks_indent_and_close_themselves() {
        let mut w = Writer::default();
        w.block("fn f()", |w| {
            w.line("var x = 0.0;");
            w.if_else(
                "x < 1.0",
                |w| w.line("x = 1.0;"),
                "else",
                |w| {
                    w.block("loop", |w| w.line("break;"));
                },
            );
            w.scope(|w| w.line("let y = x;"));
        });
        assert_eq!(
            w.finish(),
            "fn f() {\n    var x = 0.0;\n    if x < 1.0 {\n        x = 1.0;\n    } else {\n        loop {\n            break;\n        }\n    }\n    {\n        let y = x;\n    }\n}\n"
        );
    }
}
