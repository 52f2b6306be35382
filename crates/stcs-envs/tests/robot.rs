//! Behaviour of the light-seeking robot task through its public API.

use proptest::prelude::*;
use rand::Rng;
use stcs::env::{scale_into, Environment};
use stcs::net::Activation;
use stcs::rng::rng_from_seed;
use stcs_envs::robot::{LightInput, LowLow, Robot, RobotConfig, StartHeading, WallContact};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

const IR_LEFT: usize = 0;
const IR_FRONT: usize = 1;
const LIGHT_FRONT: usize = 4;

fn quiet() -> Robot {
    Robot::new(RobotConfig {
        ir_noise: 0.0,
        light_noise: 0.0,
        slip_noise: 0.0,
        ..RobotConfig::default()
    })
    .unwrap()
}

fn place(robot: &mut Robot, x: f64, y: f64, heading: f64) -> [f64; 6] {
    let mut obs = [0.0; 6];
    robot.set_true_state(&[x, y, heading], &mut obs).unwrap();
    obs
}

#[test]
fn public_types_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Robot>();
    check::<RobotConfig>();
    check::<stcs_envs::robot::ScriptedController>();
}

#[test]
fn ir_is_zero_in_open_space_and_rises_monotonely_towards_a_wall() {
    let mut robot = quiet();
    let r = robot.robot_radius();
    let obs = place(&mut robot, -0.85, -0.85, FRAC_PI_4);
    assert_eq!(&obs[..3], &[0.0, 0.0, 0.0]);
    // Facing the right wall below the box, closing in.
    let mut last = -1.0;
    let mut x = 0.85;
    while x < 1.0 - r {
        let obs = place(&mut robot, x, -0.85, 0.0);
        assert!(
            obs[IR_FRONT] >= last,
            "IR fell from {last} to {} at x = {x}",
            obs[IR_FRONT]
        );
        assert!((0.0..=1.0).contains(&obs[IR_FRONT]));
        last = obs[IR_FRONT];
        x += 0.001;
    }
    assert!(last > 0.9, "IR at contact only {last}");
    // The side sensor sees the wall the robot drives along.
    let obs = place(&mut robot, 0.0, -1.0 + r + 0.005, PI);
    assert!(obs[IR_LEFT] > 0.5 && obs[IR_FRONT] == 0.0, "{obs:?}");
}

#[test]
fn light_rises_facing_the_light_and_falls_turning_away() {
    let mut robot = quiet();
    let mut last = f64::INFINITY;
    let toward = FRAC_PI_4; // (1, 1) from (-0.8, -0.8)
    for k in 0..=36 {
        let obs = place(&mut robot, -0.8, -0.8, toward + k as f64 * PI / 36.0);
        assert!(
            obs[LIGHT_FRONT] <= last + 1e-12,
            "light rose turning away at step {k}"
        );
        last = obs[LIGHT_FRONT];
    }
    let facing = place(&mut robot, -0.8, -0.8, toward)[LIGHT_FRONT];
    let side = place(&mut robot, -0.8, -0.8, toward + FRAC_PI_2)[LIGHT_FRONT];
    let away = place(&mut robot, -0.8, -0.8, toward + PI)[LIGHT_FRONT];
    assert!(facing > 0.3 && facing < 1.0, "facing {facing}");
    assert!(side < 0.1 * facing, "side {side}");
    assert_eq!(away, 0.0);
    // Closer to the light, brighter.
    let near = place(&mut robot, -0.7, -0.7, toward)[LIGHT_FRONT];
    assert!(near > facing);
}

/// `light_input = "dark_high"` is the default reading mirrored: 1 facing
/// away, lower facing the light; IR is unchanged.
#[test]
fn dark_high_light_input_mirrors_the_default() {
    let mut bright = quiet();
    let mut dark = Robot::new(RobotConfig {
        light_input: LightInput::DarkHigh,
        ..bright.config().clone()
    })
    .unwrap();
    for heading in [0.0, FRAC_PI_4, 1.0, PI] {
        for (x, y) in [(-0.8, -0.8), (0.9, 0.3), (-0.95, 0.0)] {
            let b = place(&mut bright, x, y, heading);
            let d = place(&mut dark, x, y, heading);
            assert_eq!(b[..3], d[..3], "IR differs");
            for i in 3..6 {
                assert!((b[i] + d[i] - 1.0).abs() < 1e-12, "{b:?} {d:?}");
            }
        }
    }
    assert_eq!(
        place(&mut dark, -0.8, -0.8, FRAC_PI_4 + PI)[LIGHT_FRONT],
        1.0
    );
}

/// Narrow bumpers at ±45° miss a head-on contact: the robot is blocked at
/// the wall but does not bump; a contact at 45° still bumps.
#[test]
fn narrow_bumpers_miss_a_head_on_contact() {
    let mut robot = Robot::new(RobotConfig {
        bumper_half_width: 15.0,
        slip_noise: 0.0,
        ..RobotConfig::default()
    })
    .unwrap();
    let mut rng = rng_from_seed(7);
    let mut obs = [0.0; 6];
    place(&mut robot, 0.9, -0.85, 0.0);
    for _ in 0..40 {
        assert!(!robot.step(0, &mut rng, &mut obs).forced_drop);
    }
    assert_eq!(robot.bumps(), 0);
    assert!(robot.pose().x > 0.9 && robot.pose().x < 1.0 - robot.robot_radius() + 1e-9);
    place(&mut robot, 0.9, -0.6, FRAC_PI_4);
    let bumped = (0..40).any(|_| robot.step(0, &mut rng, &mut obs).forced_drop);
    assert!(bumped, "no bump at 45 degrees");
}

/// Narrow bumpers, a wall met at 10° off head-on (outside the bumpers):
/// with `stop` the robot stays where it touched; with `slide` it keeps
/// moving along the wall, at the wall, without bumping.
#[test]
fn a_grazing_contact_stops_or_slides_along_the_wall() {
    let run = |wall_contact| {
        let mut robot = Robot::new(RobotConfig {
            bumper_half_width: 15.0,
            wall_contact,
            ..quiet().config().clone()
        })
        .unwrap();
        let r = robot.robot_radius();
        let mut rng = rng_from_seed(11);
        let mut obs = [0.0; 6];
        // Heading 10° left of the +x wall's normal, 2 cm from it.
        place(&mut robot, 1.0 - r - 0.02, -0.5, 10f64.to_radians());
        for _ in 0..60 {
            assert!(!robot.step(0, &mut rng, &mut obs).forced_drop);
        }
        assert_eq!(robot.bumps(), 0);
        // At the wall: within one 16 ms substep (1.2 mm) of it.
        let p = robot.pose();
        assert!(
            p.x <= 1.0 - r + 1e-9 && p.x > 1.0 - r - 0.0013,
            "x = {}",
            p.x
        );
        p.y
    };
    let stopped = run(WallContact::Stop);
    let slid = run(WallContact::Slide);
    // To the wall the robot covers 2 cm / cos 10° in y: 0.35 cm.
    assert!((stopped - (-0.5 + 0.02 * 10f64.to_radians().tan())).abs() < 0.005);
    // Sliding, each further step moves it 4.8 mm * sin 10° = 0.83 mm along.
    assert!(
        slid > stopped + 0.02,
        "slid to {slid}, stopped at {stopped}"
    );
}

#[test]
fn driving_into_a_wall_blocks_and_bumps() {
    let mut robot = Robot::default();
    let r = robot.robot_radius();
    let mut rng = rng_from_seed(7);
    let mut obs = [0.0; 6];
    robot.reset(&mut rng, &mut obs);
    assert_eq!(robot.bumps(), 0);
    place(&mut robot, 0.9, -0.85, 0.0);
    let mut steps = 0;
    let out = loop {
        let before = robot.pose();
        let out = robot.step(0, &mut rng, &mut obs);
        steps += 1;
        if out.forced_drop {
            // Blocked at the wall (within one step of it), then reversed
            // 10 cm straight back (slip turns the heading a little).
            let after = robot.pose();
            let contact_x = after.x + 0.10 * after.heading.cos();
            assert!(contact_x <= 1.0 - r + 1e-9);
            assert!(
                contact_x > 1.0 - r - 0.0054,
                "stopped {} short",
                1.0 - r - contact_x
            );
            assert!(contact_x >= before.x - 1e-9);
            let reversed_y = before.y - 0.10 * after.heading.sin();
            assert!((after.y - reversed_y).abs() < 0.001, "{before:?} {after:?}");
            assert!((after.heading - before.heading).abs() < 0.02);
            break out;
        }
        assert!(steps < 30, "no bump");
    };
    assert!(!out.done && out.reward == 0.0);
    assert_eq!(robot.bumps(), 1);
    assert!((14..=18).contains(&steps), "{steps} steps for ~7 cm");
    // reset clears the counter
    robot.reset(&mut rng, &mut obs);
    assert_eq!(robot.bumps(), 0);
}

#[test]
fn reversing_into_a_wall_only_blocks() {
    let mut robot = quiet();
    let r = robot.robot_radius();
    let mut rng = rng_from_seed(3);
    let mut obs = [0.0; 6];
    place(&mut robot, -1.0 + r + 0.002, 0.0 - 0.8, 0.0);
    for _ in 0..5 {
        let out = robot.drive(-10.0, -10.0, &mut rng, &mut obs);
        assert!(!out.forced_drop);
    }
    assert_eq!(robot.bumps(), 0);
    let p = robot.pose();
    assert!(p.x >= -1.0 + r && p.x < -1.0 + r + 0.0013, "x = {}", p.x);
    assert_eq!(p.heading, 0.0);
}

#[test]
fn a_robot_pressed_into_a_corner_can_turn_out() {
    let mut robot = quiet();
    let r = robot.robot_radius();
    let mut rng = rng_from_seed(5);
    let mut obs = [0.0; 6];
    place(&mut robot, -1.0 + r + 1e-4, -1.0 + r + 1e-4, 1.75 * PI);
    let mut free = false;
    for _ in 0..40 {
        if !robot.step(1, &mut rng, &mut obs).forced_drop {
            free = true;
            break;
        }
    }
    assert!(free, "stuck at {:?}", robot.pose());
}

/// Golden trajectory: a fixed action sequence from a fixed seed. A change
/// here means the simulation or its random stream changed; update the pinned
/// values only on purpose, saying why in the commit.
#[test]
fn golden_trajectory() {
    let mut robot = Robot::default();
    let mut rng = rng_from_seed(2024);
    let mut obs = [0.0; 6];
    robot.reset(&mut rng, &mut obs);
    let actions = (0..400)
        .map(|_| 0)
        .chain((0..40).map(|_| 1))
        .chain((0..30).map(|_| 2));
    let mut drops = 0;
    for a in actions {
        drops += usize::from(robot.step(a, &mut rng, &mut obs).forced_drop);
    }
    let s = robot.true_state();
    let pinned_state = [-0.8587806505655999, 0.47209212999925465, 2.053490651549229];
    let pinned_obs = [
        0.0,
        0.0,
        0.0,
        0.02757741942070102,
        0.049705298887132744,
        0.9991068253316941,
    ];
    // (1e-9 leaves room for last-bit differences of sin/cos between platforms.)
    for (a, b) in s.iter().zip(&pinned_state) {
        assert!((a - b).abs() < 1e-9, "state {s:?}");
    }
    for (a, b) in obs.iter().zip(&pinned_obs) {
        assert!((a - b).abs() < 1e-9, "obs {obs:?}");
    }
    assert_eq!(drops, 7);
    assert_eq!(robot.bumps(), 7);
}

#[test]
fn starts_satisfy_the_constraints() {
    let mut robot = Robot::default();
    let r = robot.robot_radius();
    let mut rng = rng_from_seed(11);
    let mut obs = [0.0; 6];
    let (mut min_sum, mut max_sum) = (f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..3000 {
        robot.reset(&mut rng, &mut obs);
        let s = robot.true_state();
        let (x, y, h) = (s[0], s[1], s[2]);
        assert!(x + y < -1.5);
        assert!(x >= -1.0 + r && y >= -1.0 + r && x <= 1.0 - r && y <= 1.0 - r);
        assert!(robot.is_free(x, y));
        assert!((0.0..2.0 * PI).contains(&h));
        min_sum = min_sum.min(x + y);
        max_sum = max_sum.max(x + y);
    }
    // The whole start triangle is used.
    assert!(min_sum < -1.9 && max_sum > -1.52, "{min_sum} {max_sum}");
}

#[test]
fn the_goal_is_x_plus_y_above_1_6() {
    let mut robot = quiet();
    let mut rng = rng_from_seed(1);
    assert!(robot.in_goal(0.8, 0.8001) && !robot.in_goal(0.8, 0.8));
    let mut obs = [0.0; 6];
    place(&mut robot, 0.79, 0.79, FRAC_PI_4);
    let mut steps = 0;
    loop {
        let out = robot.step(0, &mut rng, &mut obs);
        steps += 1;
        let s = robot.true_state();
        if s[0] + s[1] > 1.6 {
            assert!(out.done && out.reward == 1000.0);
            break;
        }
        assert!(!out.done && out.reward == 0.0);
    }
    // Δ(x + y) = 0.02 needs 0.02/√2 = 14.1 mm at 4.8 mm per step.
    assert_eq!(steps, 3);
}

#[test]
fn decode_all_four_bit_patterns() {
    let robot = Robot::default();
    let act = |out1, out2| Activation {
        out1,
        out2,
        dont_match: false,
        extra: 0,
    };
    assert_eq!(robot.decode(act(true, true)), Some(0));
    assert_eq!(robot.decode(act(true, false)), Some(1));
    assert_eq!(robot.decode(act(false, true)), Some(2));
    assert_eq!(robot.decode(act(false, false)), None);
    let forward = Robot::new(RobotConfig {
        low_low: LowLow::Forward,
        ..RobotConfig::default()
    })
    .unwrap();
    assert_eq!(forward.decode(act(false, false)), Some(0));
    for (o1, o2) in [(true, true), (true, false), (false, true)] {
        assert_eq!(forward.decode(act(o1, o2)), robot.decode(act(o1, o2)));
    }
}

/// `bump_turn` turns the heading after a bump's reversal, within its bound,
/// and at 0 leaves the run as it was, random draws included.
#[test]
fn bump_turn_turns_the_heading_after_a_bump() {
    let run = |bump_turn: f64| {
        let mut robot = Robot::new(RobotConfig {
            bump_turn,
            ..quiet().config().clone()
        })
        .unwrap();
        let mut rng = rng_from_seed(5);
        let mut obs = [0.0; 6];
        // Facing the west wall 1 mm away: the first forward step bumps.
        place(&mut robot, -1.0 + 0.0285 + 0.001, 0.0, PI);
        let out = robot.step(0, &mut rng, &mut obs);
        assert!(out.forced_drop);
        (robot.pose(), rng.gen::<u64>())
    };
    let (straight, draws0) = run(0.0);
    assert!((straight.heading - PI).abs() < 1e-9, "{straight:?}");
    let mut turned = 0;
    for deg in [10.0, 90.0, 180.0] {
        let (p, draws) = run(deg);
        let d = (p.heading - PI).abs();
        assert!(d <= f64::to_radians(deg) + 1e-9, "{deg}: {p:?}");
        assert_eq!((p.x, p.y), (straight.x, straight.y));
        assert_ne!(draws, draws0, "a turn draws one number");
        turned += usize::from(d > 1e-6);
    }
    assert_eq!(turned, 3);
    let bad = Robot::new(RobotConfig {
        bump_turn: 200.0,
        ..RobotConfig::default()
    });
    assert!(format!("{}", bad.unwrap_err()).contains("bump_turn"));
}

/// `low_low` is read from a config file by name; an unknown name is refused.
#[test]
fn low_low_reads_from_toml() {
    let c: RobotConfig = toml::from_str("low_low = \"forward\"").unwrap();
    assert_eq!(c.low_low, LowLow::Forward);
    assert_eq!(RobotConfig::default().low_low, LowLow::Nothing);
    let err = toml::from_str::<RobotConfig>("low_low = \"stop\"").unwrap_err();
    assert!(
        err.to_string().contains("expected `nothing` or `forward`"),
        "{err}"
    );
}

#[test]
fn forward_step_moves_4_8_mm() {
    let mut robot = quiet();
    let mut rng = rng_from_seed(9);
    let mut obs = [0.0; 6];
    place(&mut robot, -0.5, -0.8, 0.3);
    robot.step(0, &mut rng, &mut obs);
    let p = robot.pose();
    let d = (p.x + 0.5).hypot(p.y + 0.8);
    assert!((d - 0.0048).abs() < 1e-12, "{d}");
    assert!((p.heading - 0.3).abs() < 1e-12);
    // With slip noise the step stays within ±10%.
    let mut noisy = Robot::default();
    for seed in 0..50 {
        let mut rng = rng_from_seed(seed);
        place(&mut noisy, -0.5, -0.8, 0.3);
        noisy.step(0, &mut rng, &mut obs);
        let p = noisy.pose();
        let d = (p.x + 0.5).hypot(p.y + 0.8);
        assert!(d > 0.0048 * 0.9 - 1e-12 && d < 0.0048 * 1.1 + 1e-12, "{d}");
    }
}

#[test]
fn a_90_degree_left_turn_takes_34_steps() {
    let mut robot = quiet();
    let mut rng = rng_from_seed(9);
    let mut obs = [0.0; 6];
    place(&mut robot, -0.5, -0.8, 0.0);
    let mut steps = 0;
    while robot.pose().heading < FRAC_PI_2 {
        robot.step(1, &mut rng, &mut obs);
        steps += 1;
    }
    assert_eq!(steps, 35, "34.04 steps of 2.64° each, rounded up");
    // Radius of the arc: 7.8 cm.
    let p = robot.pose();
    // (35 steps overshoot 90° by 2.5°, hence the looser y.)
    assert!(
        (p.x - (-0.5 + 0.078)).abs() < 0.002 && (p.y - (-0.8 + 0.078)).abs() < 0.005,
        "{p:?}"
    );
    // Right turns mirror left turns.
    place(&mut robot, -0.5, -0.8, FRAC_PI_2);
    for _ in 0..34 {
        robot.step(2, &mut rng, &mut obs);
    }
    assert!((robot.pose().heading - (FRAC_PI_2 - 34.0 * 0.0461538)).abs() < 1e-4);
}

#[test]
fn set_true_state_rejects_impossible_poses() {
    let mut robot = Robot::default();
    let mut obs = [0.0; 6];
    assert!(robot.set_true_state(&[0.0, 0.0, 0.0], &mut obs).is_err());
    assert!(robot.set_true_state(&[0.99, 0.0, 0.0], &mut obs).is_err());
    assert!(robot.set_true_state(&[1.5, 0.0, 0.0], &mut obs).is_err());
    assert!(robot.set_true_state(&[-0.9, -0.9], &mut obs).is_err());
    assert!(robot
        .set_true_state(&[f64::NAN, -0.9, 0.0], &mut obs)
        .is_err());
    assert!(robot
        .set_true_state(&[-0.9, -0.9, f64::INFINITY], &mut obs)
        .is_err());
    robot
        .set_true_state(&[-0.9, -0.9, -FRAC_PI_2], &mut obs)
        .unwrap();
    let s = robot.true_state();
    assert!((s[2] - 1.5 * PI).abs() < 1e-12);
    assert_eq!(robot.true_state_names(), &["x", "y", "heading"]);
}

#[test]
fn geometry_getters() {
    let robot = Robot::default();
    let a = robot.arena();
    assert_eq!((a.x_min, a.y_min, a.x_max, a.y_max), (-1.0, -1.0, 1.0, 1.0));
    let b = robot.obstacle();
    assert_eq!(b.x_max, robot.config().box_half_size);
    assert_eq!(b.x_min, -b.x_max);
    assert_eq!(robot.light_position(), [1.0, 1.0, 1.0]);
    assert_eq!(robot.goal_line(), 1.6);
    assert_eq!(robot.start_line(), -1.5);
    assert_eq!(robot.state_dim(), 6);
    assert_eq!(robot.n_actions(), 3);
    assert_eq!(robot.bounds().len(), 6);
    assert_eq!(robot.state_names().len(), 6);
}

#[test]
fn same_seed_same_trajectory() {
    let run = |seed| {
        let mut robot = Robot::default();
        let mut rng = rng_from_seed(seed);
        let mut obs = [0.0; 6];
        robot.reset(&mut rng, &mut obs);
        let mut trace = Vec::new();
        for k in 0..200 {
            robot.step(k % 3, &mut rng, &mut obs);
            trace.extend_from_slice(&obs);
            trace.extend(robot.true_state());
        }
        trace
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

#[test]
fn generality_probes_are_scaled_observations() {
    let robot = Robot::default();
    let probes = robot.generality_probes();
    assert_eq!(probes.len(), 256);
    assert!(probes
        .iter()
        .all(|p| p.len() == 6 && p.iter().all(|v| (0.0..=1.0).contains(v))));
    assert_eq!(probes, robot.generality_probes());
}

#[test]
fn optimum_is_near_640_agent_steps() {
    let robot = Robot::default();
    let opt = robot.optimum(300).unwrap();
    assert!((630.0..650.0).contains(&opt.agent_steps), "{opt:?}");
    assert!(opt.macro_steps >= 3.0 && opt.macro_steps < 3.5, "{opt:?}");
    assert!(opt.static_agent_steps.is_none());
    assert_eq!(opt, robot.optimum(300).unwrap());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Scaled observations stay in [0, 1] and the robot never overlaps an
    /// obstacle, whatever the actions.
    #[test]
    fn scaled_observation_in_unit_cube(
        seed in any::<u64>(),
        actions in proptest::collection::vec(0usize..3, 1..400),
    ) {
        let mut robot = Robot::default();
        let mut rng = rng_from_seed(seed);
        let mut obs = [0.0; 6];
        let mut scaled = [0.0; 6];
        robot.reset(&mut rng, &mut obs);
        for &a in &actions {
            let out = robot.step(a, &mut rng, &mut obs);
            scale_into(&obs, robot.bounds(), &mut scaled);
            prop_assert!(scaled.iter().all(|v| (0.0..=1.0).contains(v)));
            prop_assert!(obs.iter().all(|v| v.is_finite() && *v > -0.2 && *v < 1.2));
            let p = robot.pose();
            prop_assert!(robot.is_free(p.x, p.y), "overlap at {:?}", p);
            if out.done {
                robot.reset(&mut rng, &mut obs);
            }
        }
    }
}

/// `ir_range` stretches the IR lookup table: a wall 7 cm ahead is out of
/// range at the default 5 cm and reads `1 − 7/10` at 10 cm; a wall 3 cm
/// ahead reads `1 − 3/5` and `1 − 3/10`. Out of range is refused.
#[test]
fn ir_range_sets_where_the_ir_sensors_stop_seeing() {
    let front = |ir_range: f64, gap: f64| {
        let mut robot = Robot::new(RobotConfig {
            ir_range,
            ..quiet().config().clone()
        })
        .unwrap();
        // Facing the west wall: the front sensor sits 2.7 cm ahead of the
        // centre, so the centre is `gap + 0.027` from the wall.
        place(&mut robot, -1.0 + gap + 0.027, 0.0, PI)[1]
    };
    assert_eq!(front(0.05, 0.07), 0.0);
    assert!((front(0.10, 0.07) - 0.3).abs() < 1e-9);
    assert!((front(0.05, 0.03) - 0.4).abs() < 1e-9);
    assert!((front(0.10, 0.03) - 0.7).abs() < 1e-9);
    assert_eq!(RobotConfig::default().ir_range, 0.05);
    for bad in [0.0, -0.1, 0.6, f64::NAN] {
        let e = Robot::new(RobotConfig {
            ir_range: bad,
            ..RobotConfig::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("ir_range"), "{e}");
    }
}

/// `start_heading = "light"` starts the robot facing the light from the
/// same positions as `uniform`, and reads from a config file by name.
#[test]
fn start_heading_light_faces_the_light_from_the_same_starts() {
    let start = |start_heading: StartHeading| {
        let robot = Robot::new(RobotConfig {
            start_heading,
            ..RobotConfig::default()
        })
        .unwrap();
        let mut rng = rng_from_seed(11);
        let poses: Vec<_> = (0..50).map(|_| robot.sample_start(&mut rng)).collect();
        (poses, rng.gen::<u64>())
    };
    let (uniform, after_u) = start(StartHeading::Uniform);
    let (light, after_l) = start(StartHeading::Light);
    assert_eq!(after_u, after_l, "the same draws");
    let mut differ = 0;
    for (u, l) in uniform.iter().zip(&light) {
        assert_eq!((u.x, u.y), (l.x, l.y));
        let want = (1.0 - l.y).atan2(1.0 - l.x);
        assert!((l.heading - want).abs() < 1e-12, "{l:?}");
        differ += usize::from((u.heading - l.heading).abs() > 1e-6);
    }
    assert!(differ > 40);
    let c: RobotConfig = toml::from_str("start_heading = \"light\"").unwrap();
    assert_eq!(c.start_heading, StartHeading::Light);
    assert!(toml::from_str::<RobotConfig>("start_heading = \"north\"").is_err());
}
