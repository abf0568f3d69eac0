mod common;
use arching::*;
use common::reference::{RefWall, propagate};
use rand::SeedableRng;

#[test]
fn smoke_matches_reference() {
    let mut rng = DefaultRng::seed_from_u64(9);
    for (l, h, rc, alpha) in [
        (1usize, 3usize, 0.5, 0.5),
        (5, 10, 0.5, 0.83),
        (30, 60, 0.5, 0.85),
        (7, 20, 0.0, 0.2),
        (7, 20, 1.0, 0.9),
        (4, 9, 1.2, 0.9),
    ] {
        let params = Params::builder()
            .with_half_width(l)
            .with_height(h)
            .with_threshold(rc)
            .with_alpha(alpha)
            .build()
            .unwrap();
        for _ in 0..50 {
            let lat = Lattice::uniform(&params, &mut rng).unwrap();
            for (wall, rw) in [
                (
                    Box::new(AnchoringWall) as Box<dyn WallRule>,
                    RefWall::Anchoring { alpha },
                ),
                (
                    Box::new(FrictionWall::new(0.3).unwrap()),
                    RefWall::Friction { mu: 0.3 },
                ),
                (Box::new(ReflectingWall), RefWall::Reflecting),
                (Box::new(PeriodicSides), RefWall::Periodic),
            ] {
                let mut p = Propagator::with_wall(&params, wall);
                let f = p.field(&lat, 3.0).unwrap();
                let r = propagate(&lat, 3.0, rc, rw);
                let b = f.balance();
                assert!(
                    (b.free_surface() - r.free_surface).abs() <= 1e-12 * 3.0,
                    "{l} {h} {rc} {rw:?}: {} vs {}",
                    b.free_surface(),
                    r.free_surface
                );
                assert!((b.walls() - r.walls_total).abs() <= 1e-12 * 3.0);
                for n in 0..=h {
                    for j in 0..(2 * l + 1) {
                        let i = j as isize - l as isize;
                        assert!(
                            (f.load(i, n).unwrap() - r.loads[n][j]).abs() <= 1e-12,
                            "load {i} {n}"
                        );
                        assert_eq!(
                            f.is_loaded(i, n),
                            r.loads[n][j] > 0.0,
                            "support {i} {n} {rw:?}"
                        );
                    }
                }
                assert_eq!(p.transmits(&lat).unwrap(), r.free_surface > 0.0);
            }
        }
    }
}
