//! Getting data out without a detour: the load field of a running process, flat
//! layouts and their inverses, what a wall rule is told, `Display` texts, the crate's
//! `Result`, and `alpha_c` with custom rules.

use arching::analysis::alpha_c_with;
use arching::rand::SeedableRng;
use arching::{
    AnchoringWall, ConstantQ, DefaultRng, Drawing, Error, FrictionWall, Lattice, Params,
    Propagator, StickSlipProcess, UniformQ, WallGrain, WallRule,
};
use std::sync::Mutex;

fn small(l: usize) -> Params {
    Params::builder()
        .with_half_width(l)
        .with_alpha(0.8)
        .build()
        .unwrap()
}

#[test]
fn process_field_is_the_field_of_its_lattice_and_touches_nothing() {
    let params = small(8);
    let mut p = StickSlipProcess::new(params, 5).unwrap();
    let mut twin = StickSlipProcess::new(params, 5).unwrap();
    p.run_steps(40, &mut ()).unwrap();
    twin.run_steps(40, &mut ()).unwrap();
    let field = p.field(3.0).unwrap();
    let direct = Propagator::new(&params).field(p.lattice(), 3.0).unwrap();
    assert_eq!(field, direct);
    // Taking the field is not a step and draws nothing.
    p.run_steps(200, &mut ()).unwrap();
    twin.run_steps(200, &mut ()).unwrap();
    assert_eq!((p.k(), p.t()), (twin.k(), twin.t()));
    assert_eq!(p.lattice(), twin.lattice());
}

#[test]
fn process_field_under_lazy_drawing_leaves_the_stream_alone() {
    let params = small(8);
    let mut p = StickSlipProcess::new(params, 9)
        .unwrap()
        .with_drawing(Drawing::Lazy);
    let mut twin = StickSlipProcess::new(params, 9)
        .unwrap()
        .with_drawing(Drawing::Lazy);
    let mut saw_partial = false;
    for _ in 0..300 {
        p.step().unwrap();
        twin.step().unwrap();
        saw_partial |= !p.lattice().is_drawn();
        let field = p.field(1.0).unwrap();
        assert!(field.balance().conservation_error() < 1e-12);
        // The rows drawn so far are the ones the field saw.
        for (n, row) in p.lattice().q_rows().enumerate() {
            assert_eq!(row.len(), params.width(), "row {n}");
        }
    }
    assert!(saw_partial, "lazy drawing never left rows undrawn");
    assert_eq!((p.k(), p.t()), (twin.k(), twin.t()));
    assert_eq!(p.lattice(), twin.lattice());
}

#[test]
fn flat_layouts_match_the_indexed_accessors() {
    let params = Params::builder()
        .with_half_width(4)
        .with_height(6)
        .with_alpha(0.7)
        .build()
        .unwrap();
    let mut rng = DefaultRng::seed_from_u64(3);
    let lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let (q, walls) = lattice.to_parts().unwrap();
    let w = params.width();
    assert_eq!((q.len(), walls.len()), (params.grains(), params.rows()));
    for n in 0..params.rows() {
        for i in -4isize..=4 {
            let j = (i + 4) as usize;
            assert_eq!(Some(q[n * w + j]), lattice.q(i, n), "q({i}, {n})");
        }
        assert_eq!(lattice.wall_numbers()[n], walls[n]);
    }
    assert_eq!(lattice.q_rows().flatten().count(), params.grains());
    let back = Lattice::from_parts(&params, UniformQ, q, walls).unwrap();
    assert_eq!(back, lattice);

    let field = Propagator::new(&params).field(&lattice, 2.0).unwrap();
    let loads = field.loads();
    assert_eq!(loads.len(), params.grains());
    for n in 0..params.rows() {
        let row: Vec<f64> = field.row(n).collect();
        assert_eq!(row.len(), w);
        for i in -4isize..=4 {
            let j = (i + 4) as usize;
            assert_eq!(Some(loads[n * w + j]), field.load(i, n));
            assert_eq!(row[j], loads[n * w + j]);
        }
    }
    assert_eq!(field.row(params.rows()).len(), 0);
    assert_eq!(field.wall_loads().len(), params.rows());
}

#[test]
fn to_parts_refuses_a_partly_drawn_lattice() {
    let params = small(5);
    let mut lattice = Lattice::uniform(&params, &mut DefaultRng::seed_from_u64(1)).unwrap();
    lattice.redraw_all_lazy();
    let e = lattice.to_parts().unwrap_err();
    assert!(matches!(e, Error::Setting { .. }), "{e}");
    assert_eq!(lattice.q_rows().len(), 0);
    assert!(lattice.wall_numbers().is_empty());
}

/// Records the heights a rule is told.
#[derive(Debug, Default)]
struct Heights(Mutex<Vec<usize>>);

impl WallRule for Heights {
    fn wall_fraction(&self, grain: &WallGrain) -> f64 {
        self.0.lock().unwrap().push(grain.height);
        AnchoringWall.wall_fraction(grain)
    }
}

#[test]
fn a_wall_rule_is_told_the_height_of_the_lattice_it_is_on() {
    let rule = Heights::default();
    for l in [3, 7, 12] {
        let params = Params::builder()
            .with_half_width(l)
            .with_alpha(1.0)
            .build()
            .unwrap();
        let lattice = Lattice::new(
            &params,
            ConstantQ::new(0.5).unwrap(),
            &mut DefaultRng::seed_from_u64(1),
        )
        .unwrap();
        rule.0.lock().unwrap().clear();
        Propagator::with_wall(&params, &rule)
            .propagate(&lattice, 1.0)
            .unwrap();
        let seen = rule.0.lock().unwrap();
        assert!(!seen.is_empty());
        assert!(seen.iter().all(|&h| h == 2 * l), "L = {l}: {seen:?}");
    }
}

#[test]
fn display_texts() {
    let p = Params::builder()
        .with_half_width(10)
        .with_aspect_ratio(3.0)
        .with_threshold(f64::INFINITY)
        .build()
        .unwrap();
    assert_eq!(
        p.to_string(),
        "L = 10, H = 60 (b = 3), R_c = inf, alpha = 0.838, p = 0.01, dF = 1, dt = 1"
    );
    let lattice = Lattice::new(
        &p,
        ConstantQ::new(0.5).unwrap(),
        &mut DefaultRng::seed_from_u64(1),
    )
    .unwrap();
    let b = Propagator::new(&p).propagate(&lattice, 1.0).unwrap();
    // No arching and q = 1/2: load reaches the top row.
    let text = format!("{b:.2}");
    assert!(text.starts_with("F = 1.00, F_w = "), "{text}");
    assert!(text.ends_with("(slips)"), "{text}");
    let at_rest = Propagator::new(&p).propagate(&lattice, 0.0).unwrap();
    assert_eq!(at_rest.to_string(), "F = 0, F_w = 0, F_fs = 0 (sticks)");
}

#[test]
fn result_alias_takes_a_second_parameter() {
    fn parse(s: &str) -> arching::Result<u32, std::num::ParseIntError> {
        s.parse()
    }
    fn build(l: usize) -> arching::Result<Params> {
        Params::builder().with_half_width(l).build()
    }
    assert_eq!(parse("12"), Ok(12));
    assert!(build(0).is_err());
}

#[test]
fn alpha_c_with_custom_rules_moves_with_the_rules() {
    let params = Params::builder()
        .with_half_width(5)
        .with_noise(0.1)
        .build()
        .unwrap();
    let paper = alpha_c_with(&params, UniformQ, AnchoringWall)
        .with_target_error(0.005)
        .with_seed(2)
        .run()
        .unwrap();
    let same = arching::analysis::alpha_c(&params)
        .with_target_error(0.005)
        .with_seed(2)
        .run()
        .unwrap();
    // `alpha_c` is `alpha_c_with` the paper's rules: the same numbers.
    assert_eq!(paper.alpha_c, same.alpha_c);
    // A friction wall ignores alpha, so pi_J does not cross 1/2 as alpha moves: the
    // search must say so rather than return a number (which it would if the rule
    // were not used).
    let e = alpha_c_with(&params, UniformQ, FrictionWall::new(0.3).unwrap())
        .with_target_error(0.005)
        .run()
        .unwrap_err();
    assert!(matches!(e, Error::InsufficientData { .. }), "{e}");
}
