//! The CPU reference against cases worked out by hand: a pendulum's
//! small-angle period, energy conservation of an undamped chain, a slide in
//! free fall (the Euler step's closed form), and the limit penalty's
//! steady state; the planner's reach distance over the Obstacle panel.

use std::path::Path;

use bodygen::dynamics::{Data, energy, kinematics, step};
use bodygen::mjcf;
use bodygen::model::Model;

fn model(xml: &str) -> Model {
    mjcf::load_str(xml, Path::new("<test>")).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn pendulum_small_angle_period() {
    // Mass m at length L below a hinge, with a small own inertia I0:
    // T = 2π √((m L² + I0) / (m g L)).
    let (m, l, i0, g): (f64, f64, f64, f64) = (2.0, 0.7, 0.001, 9.81);
    let xml = format!(
        r#"<mujoco><option timestep="0.0002"/><worldbody><body>
             <joint name="swing" axis="0 1 0"/>
             <inertial pos="0 0 -{l}" mass="{m}" diaginertia="{i0} {i0} {i0}"/>
           </body></worldbody></mujoco>"#
    );
    let model = model(&xml);
    let expected = 2.0 * std::f64::consts::PI * ((m * l * l + i0) / (m * g * l)).sqrt();
    let mut d = Data::new(&model);
    d.qpos[0] = 0.02;
    // Times of upward zero crossings, linearly interpolated.
    let mut crossings = Vec::new();
    let mut prev = (d.time, d.qpos[0]);
    while crossings.len() < 6 {
        step(&model, &mut d).expect("step");
        let q = d.qpos[0];
        if prev.1 < 0.0 && q >= 0.0 {
            crossings.push(prev.0 + (d.time - prev.0) * (-prev.1) / (q - prev.1));
        }
        prev = (d.time, q);
        assert!(d.time < 20.0, "no oscillation");
    }
    let period = (crossings[5] - crossings[0]) / 5.0;
    // Amplitude 0.02 rad lengthens the period by θ²/16 = 2.5e-5; the step adds O(h²).
    assert!(
        (period / expected - 1.0).abs() < 1e-3,
        "period {period} s, expected {expected} s"
    );
}

#[test]
fn undamped_chain_conserves_energy() {
    let xml = r#"<mujoco><option timestep="0.0001"/><worldbody>
        <body name="a"><joint name="a" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03"/>
          <body name="b" pos="0 0 -0.4"><joint name="b" axis="1 0 0" armature="0.002"/>
            <geom type="capsule" fromto="0 0 0 0.1 0 -0.3" size="0.025"/>
            <body name="c" pos="0.1 0 -0.3"><joint name="c" type="slide" axis="0 0 1" stiffness="40"/>
              <geom type="box" size="0.04 0.04 0.04"/>
            </body>
          </body>
        </body></worldbody></mujoco>"#;
    let model = model(xml);
    let mut d = Data::new(&model);
    d.qpos = vec![1.0, 0.3, 0.05];
    d.qvel = vec![1.0, -3.0, 0.5];
    let e0 = energy::total(&model, &mut d);
    // The lowest possible energy: hanging at rest, springs relaxed.
    let mut rest = Data::new(&model);
    rest.qpos = vec![0.0; 3];
    kinematics(&model, &mut rest);
    let floor = energy::potential(&model, &rest);
    let scale = e0 - floor;
    assert!(scale > 1.0, "the chain starts with {scale} J to exchange");
    let mut worst: f64 = 0.0;
    for _ in 0..100_000 {
        step(&model, &mut d).expect("step");
        worst = worst.max((energy::total(&model, &mut d) - e0).abs());
    }
    assert!(d.time > 9.99);
    assert!(
        worst < 0.01 * scale,
        "energy drifted by {worst} J of {scale} J"
    );
}

#[test]
fn slide_in_free_fall_follows_the_euler_closed_form() {
    let xml = r#"<mujoco><option timestep="0.002" gravity="0 0 -9.81"/><worldbody>
        <body><joint name="drop" type="slide" axis="0 0 1"/><geom type="sphere" size="0.1"/></body>
        </worldbody></mujoco>"#;
    let model = model(xml);
    let (g, h) = (9.81, 0.002);
    let mut d = Data::new(&model);
    for n in 1..=500u32 {
        step(&model, &mut d).expect("step");
        let n = f64::from(n);
        // Semi-implicit Euler: v_n = −g·n·h, z_n = −g·h²·n(n+1)/2.
        assert!((d.qvel[0] + g * n * h).abs() < 1e-12);
        assert!((d.qpos[0] + g * h * h * n * (n + 1.0) / 2.0).abs() < 1e-12);
    }
    // Against the continuous −g t²/2, the step's error is g·h·t/2.
    let t = d.time;
    assert!((d.qpos[0] + g * t * t / 2.0).abs() <= g * h * t / 2.0 + 1e-12);
}

#[test]
fn limit_penalty_holds_a_constant_push_at_the_predicted_depth() {
    // A torque τ held against the upper limit settles where M_jj·k·r = τ.
    let xml = r#"<mujoco><option timestep="0.001" gravity="0 0 0"/><worldbody>
        <body><joint name="j" axis="0 0 1" range="-30 30"/>
          <inertial pos="0.2 0 0" mass="1" diaginertia="0.01 0.01 0.01"/></body>
        </worldbody><actuator><motor name="m" joint="j"/></actuator></mujoco>"#;
    let model = model(xml);
    let mut d = Data::new(&model);
    d.ctrl[0] = 2.0;
    for _ in 0..3000 {
        step(&model, &mut d).expect("step");
    }
    let m_jj = 1.0 * 0.2 * 0.2 + 0.01;
    let r = 2.0 / (m_jj * model.options.limit_stiffness);
    let upper = 30f64.to_radians();
    assert!(
        (d.qpos[0] - (upper + r)).abs() < 1e-6,
        "q = {}, expected {}",
        d.qpos[0],
        upper + r
    );
    assert!(d.qvel[0].abs() < 1e-6);
}

#[test]
fn reach_distance_goes_over_the_obstacle_panel() {
    use bodygen::gpu::mirror::rollout::reach_distance;
    use bodygen::gpu::rollout::RolloutSetup;
    use bodygen::scene::Scene;
    use bodygen::scene::wall::WALL_CLEARANCE;
    use glam::Vec3;
    let setup = |env: &str| {
        let scene = Scene::load(env, "male").unwrap_or_else(|e| panic!("{e}"));
        RolloutSetup::new(&scene.model, &vec![0.5; scene.model.nu()], 0.75)
            .unwrap_or_else(|e| panic!("{e}"))
            .base
    };
    // The panel: 1 cm thick at y = 0.1, its top at z = 0.95, 1.4 m long.
    let p = setup("obstacle");
    let edge = 0.95 + WALL_CLEARANCE as f32;
    assert_eq!(p.wall_top, [0.0, 0.1, edge, 1.0]);
    assert_eq!(p.wall_normal[..2].iter().map(|v| v.abs()).sum::<f32>(), 1.0);
    assert_eq!(p.wall_along[3], 0.7);
    let close = |a: f32, b: f32| (a - b).abs() < 1e-5;
    let goal = Vec3::new(0.0, 0.2, 0.83);
    // In front of the panel at the goal's height: up to the edge and down again,
    // each leg √(0.1² + (edge − 0.83)²).
    let leg = (0.1f32.powi(2) + (edge - 0.83).powi(2)).sqrt();
    let front = Vec3::new(0.0, 0.0, 0.83);
    assert!(close(reach_distance(&p, front, goal), 2.0 * leg));
    // Sideways too: the path unfolds about the edge into a plane.
    let (left, right) = (Vec3::new(-0.3, 0.0, 0.83), Vec3::new(0.3, 0.2, 0.83));
    assert!(close(
        reach_distance(&p, left, right),
        (0.6f32.powi(2) + (2.0 * leg).powi(2)).sqrt()
    ));
    // Behind the panel, or with the straight path clearing the edge: straight.
    let behind = Vec3::new(0.2, 0.15, 1.0);
    assert_eq!(reach_distance(&p, behind, goal), behind.distance(goal));
    let high = Vec3::new(0.0, 0.0, 1.4);
    assert_eq!(reach_distance(&p, high, goal), high.distance(goal));
    // Continuous where the straight path grazes the edge.
    let graze = goal + (Vec3::new(0.0, 0.1, edge) - goal) * 2.0;
    for dz in [-1e-3, 1e-3] {
        let w = graze + Vec3::new(0.0, 0.0, dz);
        assert!((reach_distance(&p, w, goal) - w.distance(goal)).abs() < 1e-4);
    }
    // No wall in the other scenes (the chair's back does not stand on the table).
    for env in ["standing", "sitting"] {
        let p = setup(env);
        assert_eq!(p.wall_top[3], 0.0, "{env}");
        assert_eq!(reach_distance(&p, front, goal), front.distance(goal));
    }
}
