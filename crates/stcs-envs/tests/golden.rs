//! Golden trajectories: a fixed action sequence from a fixed start gives a
//! pinned trajectory. Changing a value here must be a deliberate, explained
//! commit.

use stcs::env::Environment;
use stcs::rng::rng_from_seed;
use stcs_envs::{trace, GridWorld, GridWorldConfig, MountainCar, MountainCarConfig};

fn assert_close(got: &[f64], want: &[f64], step: usize) {
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() <= 1e-12,
            "step {step}: got {got:?}, want {want:?}"
        );
    }
}

/// From (-0.5, 0): forward x3, backward x3, coast x2, forward x4.
///
/// By hand (Python `math`, same order of operations):
/// step 1: v = 0 + (0.001 + cos(-1.5) * -0.0025) = 0.001 - 0.0025 * 0.0707372016677029
///         = 0.0008231569958307428; x = -0.5 + v = -0.49917684300416926.
/// step 2: cos(3 * -0.49917684300416926) = 0.07320026840588731,
///         v = 0.0008231569958307428 + 0.001 - 0.0025 * 0.07320026840588731
///         = 0.0016401563248160246; x = -0.49753668667935325.
#[test]
fn mountain_car_trajectory() {
    let want: [[f64; 2]; 13] = [
        [-0.5, 0.0],
        [-0.49917684300416926, 0.0008231569958307428],
        [-0.49753668667935325, 0.0016401563248160246],
        [-0.4950917969323474, 0.002444889747005863],
        [-0.4938604490016134, 0.0012313479307339795],
        [-0.493851842767281, 8.606234332425187e-6],
        [-0.4950660425193298, -0.0012141997520487974],
        [-0.49649397653917815, -0.001427934019848362],
        [-0.49812497260379945, -0.0016309960646212892],
        [-0.49894683627903486, -0.0008218636752354179],
        [-0.49895342100416246, -6.584725127574864e-6],
        [-0.49814467752870206, 0.0008087434754603948],
        [-0.4965266543079306, 0.0016180232207714598],
    ];
    let mut car = MountainCar::new(MountainCarConfig::default()).unwrap();
    let actions = [2, 2, 2, 0, 0, 0, 1, 1, 2, 2, 2, 2];
    let rows = trace(&mut car, &[-0.5, 0.0], &actions, &mut rng_from_seed(0)).unwrap();
    assert_eq!(rows.len(), want.len());
    for (row, w) in rows.iter().zip(&want) {
        assert_close(&row.state, w, row.step);
        assert_eq!((row.reward, row.done), (0.0, false));
    }
}

/// From (0.93, 0.12): E x3 (the third bumps the wall), N x2, W, S x3, N.
///
/// By hand: E -> 0.93 + 0.05 = 0.98; E -> 1.03 clamped to 1.0; E stays at 1.0.
#[test]
fn grid_world_trajectory() {
    let want: [[f64; 2]; 11] = [
        [0.93, 0.12],
        [0.98, 0.12],
        [1.0, 0.12],
        [1.0, 0.12],
        [1.0, 0.17],
        [1.0, 0.22],
        [0.95, 0.22],
        [0.95, 0.17],
        [0.95, 0.12],
        [0.95, 0.07],
        [0.95, 0.12],
    ];
    let mut world = GridWorld::new(GridWorldConfig::default()).unwrap();
    let actions = [1, 1, 1, 0, 0, 3, 2, 2, 2, 0];
    let rows = trace(&mut world, &[0.93, 0.12], &actions, &mut rng_from_seed(0)).unwrap();
    assert_eq!(rows.len(), want.len());
    for (row, w) in rows.iter().zip(&want) {
        assert_close(&row.state, w, row.step);
    }
    // Back from the wall lands on 0.95 exactly: x is 1 - 1 * 0.05.
    assert_eq!(rows[6].state[0], 0.95);
}

/// Value stability of the seeded streams: the noisy observations and starts.
#[test]
fn seeded_observations_and_starts_are_pinned() {
    let mut world = GridWorld::new(GridWorldConfig::default()).unwrap();
    let mut rng = rng_from_seed(42);
    let mut obs = [0.0; 2];
    assert!(world.reset_static(&mut rng, &mut obs));
    assert_close(&obs, &[0.25785762862807277, 0.24547052600154154], 0);
    world.step(1, &mut rng, &mut obs);
    assert_close(&obs, &[0.31451682504532463, 0.2550283899533689], 1);
    world.reset(&mut rng, &mut obs);
    assert_close(
        &world.true_state(),
        &[0.793504489691729, 0.5880984664675596],
        0,
    );
    assert_close(&obs, &[0.7637760377642034, 0.5942807015522195], 0);
    let mut car = MountainCar::new(MountainCarConfig::default()).unwrap();
    car.reset(&mut rng, &mut obs);
    assert_close(&obs, &[-0.8261090910780213, 0.06066859647027634], 0);
}
