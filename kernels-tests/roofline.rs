//! The roofline's two halves: floating-point operations counted from WGSL
//! (`gpu::flops`) on hand-counted code, the peak kernel and the rollout
//! kernel's step; and the peak measured on the device.

use bodygen::gpu::flops::{Bound, Counter, rollout_step};
use bodygen::gpu::rollout::RolloutSetup;
use bodygen::scene::Scene;

mod support;
use support::device;

fn count(source: &str, function: &str, bound: Bound) -> bodygen::gpu::flops::Flops {
    let (module, info) =
        bodygen::gpu::shaders::validate_source("test", source).expect("valid WGSL");
    Counter::with_bound(&module, &info, bound)
        .function(function)
        .expect("counted")
}

/// Each rule of the count on code whose operations are counted by hand.
#[test]
fn operations_are_counted_as_the_rules_say() {
    let source = r#"
const N: u32 = 5u;
fn helper(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return dot(a, b) + length(a);            // 5 + 6 + 1
}
fn f(x: f32, v: vec3<f32>, m: mat3x3<f32>, k: i32) -> f32 {
    var s = x * x + 1.0;                      // 2
    s = fma(s, x, x);                         // 2
    let w = m * v;                            // 3 rows × (2·3 − 1) = 15
    let c = cross(v, w);                      // 9
    s += helper(v, c);                        // 12 + 1
    for (var i = 0u; i < N; i++) {            // 5 × 2
        s = s * 0.5 + x;
    }
    for (var j = 2; j <= 4; j += 1) {         // 3 × 4 (vec4 add)
        let q = vec4<f32>(s) + vec4<f32>(x);
        s = q.x;
    }
    if (k > 0) {
        s = s / x;                            // 1
    } else {
        s = sqrt(s) * x - min(s, x);          // 4: the costlier side
    }
    let n = -s;                               // 0: negation
    let i2 = k * 3 + 1;                       // 0: integers
    return n + f32(i2);                       // 1
}
"#;
    let got = count(source, "f", Bound::Most);
    assert_eq!(got.unresolved_loops, 0);
    assert_eq!(got.flops, 2 + 2 + 15 + 9 + 13 + 10 + 12 + 4 + 1);
    let unknown = r#"
fn g(x: f32, n: u32) -> f32 {
    var s = x;
    for (var i = 0u; i < n; i++) { s = s * x; }
    return s;
}
"#;
    let got = count(unknown, "g", Bound::Most);
    assert_eq!(
        (got.flops, got.unresolved_loops),
        (1, 1),
        "a loop of unknown length is counted once and said"
    );
}

/// The least and the most of data-dependent code, counted by hand: the
/// least takes an `if`'s cheaper side and a loop's first early `break`
/// (nothing near: every pass leaves at its bound), the most neither.
#[test]
fn the_least_stops_at_a_loops_first_early_break() {
    let source = r#"
const N: u32 = 4u;
fn h(x: f32, near: u32) -> f32 {
    var s = x + 1.0;                          // 1
    for (var i = 0u; i < N; i++) {
        s = s * x;                            // 1: before the break
        if ((near >> i) & 1u) == 0u {
            break;
        }
        { s = sqrt(s) + x * x; }              // 3, in a nested block
    }
    if (s > 0.0) {
        s = s * 2.0;                          // 1: the cheaper side
    } else {
        s = s / x + x * x;                    // 3: the costlier side
    }
    return s;
}
"#;
    let (least, most) = (
        count(source, "h", Bound::Least),
        count(source, "h", Bound::Most),
    );
    assert_eq!((least.flops, least.unresolved_loops), (1 + 1 + 1, 0));
    assert_eq!(
        (most.flops, most.unresolved_loops),
        (1 + 4 * (1 + 3) + 3, 0)
    );
}

/// The peak kernel, both ways: 2048 iterations of 8 vec4 multiply-adds (64
/// operations each) and the seven vec4 additions of the sum.
#[test]
fn the_peak_kernel_counts_as_its_loop_says() {
    for entry in bodygen::gpu::peak::ENTRY_POINTS {
        let flops = bodygen::gpu::peak::flops_per_invocation(entry).expect("count");
        assert_eq!(flops, 2048 * 64 + 7 * 4, "{entry}");
    }
}

/// One physics step of the specialised rollout kernel: every function is
/// counted with no loop left unread; the least and the most agree but for
/// the controls (noise), the forces (limits) and the contacts, which add between their
/// bounds (least) and every pair touching (most).
#[test]
fn a_rollout_step_is_counted_function_by_function() {
    let scene = Scene::load("obstacle", "male").expect("scene");
    let noise = vec![0.3; scene.model.nu()];
    let with = rollout_step(&RolloutSetup::new(&scene.model, &noise, 0.75).expect("setup"))
        .expect("count");
    let mut off = scene.model.clone();
    off.options.contact = false;
    let without =
        rollout_step(&RolloutSetup::new(&off, &noise, 0.75).expect("setup")).expect("count");
    for (name, least, most) in &with.by_function {
        eprintln!("{name}: {} to {} flops", least.flops, most.flops);
        assert!(least.flops > 0 && least.flops <= most.flops, "{name}");
    }
    assert_eq!(with.most.unresolved_loops, 0, "{with:?}");
    assert_eq!(with.least.unresolved_loops, 0, "{with:?}");
    // Straight-line code but for the motors' noise (controls), the joint
    // limits (forces) and the contacts.
    for (name, least, most) in &without.by_function {
        if *name != "controls" && *name != "forces" {
            assert_eq!(least, most, "{name} is straight-line code");
        }
    }
    let (_, least, most) = with
        .by_function
        .iter()
        .find(|(n, _, _)| *n == "contacts")
        .expect("contacts counted");
    assert!(!without.by_function.iter().any(|(n, _, _)| *n == "contacts"));
    assert_eq!(with.most.flops, without.most.flops + most.flops);
    assert_eq!(with.least.flops, without.least.flops + least.flops);
    assert!(
        least.flops * 5 < most.flops,
        "the bounds are cheap: {least:?} vs {most:?}"
    );
    // The mass matrix of 13 joints alone is hundreds of multiply-adds.
    assert!(without.most.flops > 1000, "{without:?}");
}

/// The peak runs on the device and gives a finite rate.
#[test]
fn the_peak_is_measured_on_the_device() {
    let Some(ctx) = device() else { return };
    let peak = bodygen::gpu::peak::measure(&ctx, 4096, 1).expect("peak");
    assert!(peak.gflops.is_finite() && peak.gflops > 0.0, "{peak:?}");
    assert_eq!(peak.invocations, 4096);
}
