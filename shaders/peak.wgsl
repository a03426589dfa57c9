// The device's arithmetic peak, as `bodygen bench --peak` measures it: each
// invocation runs eight independent chains of vec4 multiply-adds (no memory
// traffic but one store at the end), so the adapter's arithmetic throughput
// is all that limits it. Two entry points, the same operations: `fma()`
// (fused, where the device has it; lavapipe's LLVM may lower it to a slower
// sequence) and `a * m + c` (a multiply and an add, which a compiler may
// fuse); the peak is the faster. Their operations are counted from this
// code (`gpu::flops`) like the rollout kernel's.

const ITERATIONS: u32 = 2048u;

@group(0) @binding(0) var<storage, read_write> sums: array<vec4<f32>>;

@compute @workgroup_size(64)
fn fma_chains(@builtin(global_invocation_id) gid: vec3<u32>) {
    let x = f32(gid.x);
    var a0 = vec4<f32>(x, 1.0, 2.0, 3.0);
    var a1 = vec4<f32>(4.0, x, 5.0, 6.0);
    var a2 = vec4<f32>(7.0, 8.0, x, 9.0);
    var a3 = vec4<f32>(1.5, 2.5, 3.5, x);
    var a4 = vec4<f32>(x, 4.5, 5.5, 6.5);
    var a5 = vec4<f32>(7.5, x, 8.5, 9.5);
    var a6 = vec4<f32>(0.5, 1.25, x, 2.25);
    var a7 = vec4<f32>(3.25, 4.25, 5.25, x);
    // A contraction toward c / (1 - m): the values stay finite for any count.
    let m = vec4<f32>(0.999999);
    let c = vec4<f32>(1e-6);
    for (var i = 0u; i < ITERATIONS; i++) {
        a0 = fma(a0, m, c);
        a1 = fma(a1, m, c);
        a2 = fma(a2, m, c);
        a3 = fma(a3, m, c);
        a4 = fma(a4, m, c);
        a5 = fma(a5, m, c);
        a6 = fma(a6, m, c);
        a7 = fma(a7, m, c);
    }
    sums[gid.x] = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7));
}

@compute @workgroup_size(64)
fn mul_add_chains(@builtin(global_invocation_id) gid: vec3<u32>) {
    let x = f32(gid.x);
    var a0 = vec4<f32>(x, 1.0, 2.0, 3.0);
    var a1 = vec4<f32>(4.0, x, 5.0, 6.0);
    var a2 = vec4<f32>(7.0, 8.0, x, 9.0);
    var a3 = vec4<f32>(1.5, 2.5, 3.5, x);
    var a4 = vec4<f32>(x, 4.5, 5.5, 6.5);
    var a5 = vec4<f32>(7.5, x, 8.5, 9.5);
    var a6 = vec4<f32>(0.5, 1.25, x, 2.25);
    var a7 = vec4<f32>(3.25, 4.25, 5.25, x);
    // A contraction toward c / (1 - m): the values stay finite for any count.
    let m = vec4<f32>(0.999999);
    let c = vec4<f32>(1e-6);
    for (var i = 0u; i < ITERATIONS; i++) {
        a0 = a0 * m + c;
        a1 = a1 * m + c;
        a2 = a2 * m + c;
        a3 = a3 * m + c;
        a4 = a4 * m + c;
        a5 = a5 * m + c;
        a6 = a6 * m + c;
        a7 = a7 * m + c;
    }
    sums[gid.x] = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7));
}
