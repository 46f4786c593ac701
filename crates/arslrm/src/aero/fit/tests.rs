//! Tests of the τ fit: exact recovery, interval coverage, bad input, the
//! bootstrap's seed, and the snippet in a scenario.

use super::Effect::{Ceiling, Ground};
use super::*;
use crate::aero::models::{tau_ceiling, tau_ground};

const R: f64 = 0.19;
/// The paper's ceiling fit (k2 = 3.782 cm) and the nominal ground coefficient.
const CEILING: [f64; 2] = [6.924, 0.03782];
const GROUND: [f64; 2] = [1.0, 0.0];

fn gauss(seed: &mut u64) -> f64 {
    let (u, v) = (crate::lcg_unit(seed), crate::lcg_unit(seed));
    (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// `n` distances evenly over z/R in [0.5, 1.5] (ceiling) or [0.4, 1.2]
/// (ground), τ of `th` times `1 + noise N(0, 1)` (noise on the thrust).
fn synth(effect: Effect, th: [f64; 2], n: usize, noise: f64, seed: &mut u64) -> Measurements {
    let (lo, hi) = if effect == Ceiling {
        (0.5, 1.5)
    } else {
        (0.4, 1.2)
    };
    let rows = (0..n).map(|i| {
        let z_m = R * (lo + (hi - lo) * i as f64 / (n - 1) as f64);
        let row = Row {
            line: i as u64 + 2,
            z_m,
            r_m: R,
            tau: 0.0,
        };
        let tau = eval(effect, th, &row).unwrap().0 * (1.0 + noise * gauss(seed));
        Row { tau, ..row }
    });
    Measurements {
        rows: rows.collect(),
        reference_rows: 0,
    }
}

#[test]
fn t_quantiles_match_the_tables() {
    for (dof, t) in [
        (1, 12.7062),
        (2, 4.3027),
        (5, 2.5706),
        (8, 2.3060),
        (10, 2.2281),
        (15, 2.1314),
        (23, 2.0687),
        (30, 2.0423),
        (60, 2.0003),
        (120, 1.9799),
    ] {
        assert!((t975(dof) - t).abs() < 6e-5, "{dof}: {}", t975(dof));
    }
    assert!((t975(1 << 30) - 1.959964).abs() < 1e-6);
}

#[test]
fn the_fitted_models_are_the_project_s_with_their_gradients() {
    // c scales eq. (8)'s 1/16 exactly as a perturbed world's ground_scale does.
    let vehicle = crate::params::VehicleParams::default();
    let p = crate::uncertainty::Perturbation {
        ground_scale: 1.3,
        ..crate::uncertainty::Perturbation::nominal(&vehicle)
    };
    let m = p.aero_model(&crate::aero::AeroModel::new(&AeroConfig::default(), R));
    for z_m in [0.06, 0.1, 0.2, 0.5] {
        let row = Row {
            line: 0,
            z_m,
            r_m: R,
            tau: 0.0,
        };
        let g = eval(Ground, [1.3, 0.0], &row).unwrap();
        assert!((g.0 - tau_ground(z_m * m.ground_dist_scale, R)).abs() < 1e-12);
        let c = eval(Ceiling, CEILING, &row).unwrap();
        assert!((c.0 - tau_ceiling(z_m, R, CEILING[0], CEILING[1])).abs() < 1e-12);
        for (effect, th, j) in [(Ground, [1.3, 0.0], g.1), (Ceiling, CEILING, c.1)] {
            for i in 0..effect.params() {
                let at = |d: f64| {
                    eval(
                        effect,
                        [0, 1].map(|k| th[k] * if k == i { 1.0 + d } else { 1.0 }),
                        &row,
                    )
                    .unwrap()
                    .0
                };
                let fd = (at(1e-6) - at(-1e-6)) / (2e-6 * th[i]);
                assert!(
                    (fd - j[i]).abs() < 1e-6 * j[i].abs(),
                    "{effect} {i} {z_m}: {fd} vs {}",
                    j[i]
                );
            }
        }
    }
}

#[test]
fn noise_free_data_give_the_coefficients_back() {
    for (effect, th) in [
        (Ground, [1.2, 0.0]),
        (Ceiling, CEILING),
        (Ceiling, [4.0, 0.08]),
    ] {
        let m = synth(effect, th, 12, 0.0, &mut 1);
        let f = fit(&m, effect, 0, 1).unwrap();
        for (e, want) in f.params.iter().zip(th) {
            assert!(
                (e.value - want).abs() < 1e-9 * want,
                "{effect}: {e:?} vs {want}"
            );
        }
        assert!(f.rms < 1e-12, "{}", f.rms);
        // Also from a start away from the (here exact) linearisation.
        let (from, _, _) = least_squares(effect, [0.5 * th[0], 0.5 * th[1]], &m.rows).unwrap();
        assert!(
            (0..2).all(|i| (from[i] - th[i]).abs() <= 1e-9 * th[i]),
            "{from:?}"
        );
    }
}

/// 1000 data sets of 25 distances with 1.5 % noise on the thrust: each
/// 95 % interval holds the true value in 90-99 % of them, and one half as
/// wide in fewer than 90 % (the intervals are not merely wide). 1000, not
/// 200: the count's own spread at 200 (±1.5 %) put the ceiling's `k1`
/// outside 90-99 % on 2 of 80 seeds tried; 4000 data sets give 95.0 %,
/// 95.4 % and 95.0 %.
#[test]
fn intervals_cover_the_true_values() {
    let mut seed = 2020;
    for (effect, th) in [(Ground, GROUND), (Ceiling, CEILING)] {
        let mut hits = [[0; 2]; 2];
        for _ in 0..1000 {
            let f = fit(&synth(effect, th, 25, 0.015, &mut seed), effect, 0, 0).unwrap();
            for (i, e) in f.params.iter().enumerate() {
                let (off, half) = ((e.value - th[i]).abs(), e.ci[1] - e.value);
                hits[i][0] += usize::from(off <= half);
                hits[i][1] += usize::from(off <= 0.5 * half);
            }
        }
        for (i, [full, half]) in hits.iter().take(effect.params()).enumerate() {
            assert!(
                (900..=990).contains(full),
                "{effect} {i}: {full} of 1000 inside"
            );
            assert!(
                *half < 900,
                "{effect} {i}: {half} of 1000 inside half the interval"
            );
        }
    }
}

#[test]
fn free_air_rows_are_averaged_per_command_and_a_free_thrust_cell_wins() {
    let text = "# bench log\nCommand,Distance,THRUST,radius,free_thrust\n1500,inf,9.9,,\n\
                1500,,10.1,,\n1500,0.1,14,,\n1600, 0.2 ,16.5,0.2,\n1600,INF,15,,\n1600,0.3,16.2,,\n1600,0.4,16,,12.5\n";
    let m = Measurements::parse(text, R).unwrap();
    assert_eq!(m.reference_rows, 3);
    let want = [
        (5, 0.1, R, 1.4),
        (6, 0.2, 0.2, 1.1),
        (8, 0.3, R, 1.08),
        (9, 0.4, R, 1.28),
    ];
    assert_eq!(m.rows.len(), want.len());
    for (row, (line, z_m, r_m, tau)) in m.rows.iter().zip(want) {
        assert_eq!((row.line, row.z_m, row.r_m), (line, z_m, r_m));
        assert!((row.tau - tau).abs() < 1e-12, "{row:?}");
    }
}

#[test]
fn bad_input_names_the_field_and_the_line() {
    let head = "distance,thrust,free_thrust\n0.1,14,10\n";
    for (rows, want) in [
        ("0.2,abc,10\n", "line 3: thrust: `abc` is not a number"),
        ("NaN,11,10\n", "line 3: distance: NaN"),
        (
            "-0.2,11,10\n",
            "line 3: distance: must be a finite number > 0, got -0.2",
        ),
        (
            "0.2,0,10\n",
            "line 3: thrust: must be a finite number > 0, got 0",
        ),
        ("0.2,,10\n", "line 3: thrust: empty"),
        (
            "0.2,11,-inf\n",
            "line 3: free_thrust: must be a finite number > 0, got -inf",
        ),
        (
            "0.9,9.9,10\n",
            "line 3: thrust: thrust / free thrust = 0.99: tau <= 1",
        ),
        ("0.2,11,10,7\n", "line 3: csv: CSV error"),
    ] {
        let e = Measurements::parse(&format!("{head}{rows}"), R)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "{rows:?}: {e}");
    }
    for (text, want) in [
        ("thrust,free_thrust\n14,10\n", "line 1: distance: no such column (header: thrust,free_thrust)"),
        ("distance,thrust\n0.1,14\n", "line 1: free_thrust: no such column (header: distance,thrust), and no free-air row"),
        ("distance,thrust,command\n,10,a\n0.1,14,a\n0.2,11,b\n", "line 4: free_thrust: empty, and no free-air row (empty or inf distance) for command `b`"),
        ("distance,thrust,free_thrust,radius\n0.1,14,10,0\n", "line 2: radius: must be"),
    ] {
        let e = Measurements::parse(text, R).unwrap_err().to_string();
        assert!(e.starts_with(want), "{text:?}: {e}");
    }
    let two =
        Measurements::parse("distance,thrust,free_thrust\n0.1,14,10\n0.2,11,10\n", R).unwrap();
    assert_eq!(
        fit(&two, Ceiling, 0, 0),
        Err(FitError::TooFewRows {
            rows: 2,
            needed: 3,
            effect: Ceiling
        })
    );
    // One distance determines c but not (k1, k2).
    let one = Measurements::parse(
        "distance,thrust,free_thrust\n0.1,14,10\n0.1,14.1,10\n0.1,13.9,10\n",
        R,
    )
    .unwrap();
    let e = fit(&one, Ceiling, 0, 0).unwrap_err();
    assert!(
        matches!(e, FitError::NotConverged { .. }) && e.to_string().contains("singular"),
        "{e}"
    );
    assert!(fit(&one, Ground, 0, 0).is_ok());
}

#[test]
fn the_bootstrap_is_reproducible_from_its_seed() {
    let m = synth(Ceiling, CEILING, 25, 0.015, &mut 5);
    let a = fit(&m, Ceiling, 300, 42).unwrap();
    assert_eq!(a, fit(&m, Ceiling, 300, 42).unwrap());
    let b = fit(&m, Ceiling, 300, 43).unwrap();
    let (ba, bb) = (a.bootstrap.clone().unwrap(), b.bootstrap.unwrap());
    assert_ne!(ba.ci, bb.ci);
    assert_eq!(ba.failed, 0);
    // Percentile and covariance intervals tell the same story.
    for (e, ci) in a.params.iter().zip(&ba.ci) {
        let ratio = (ci[1] - ci[0]) / (e.ci[1] - e.ci[0]);
        assert!(
            ci[0] < e.value && e.value < ci[1] && (0.6..1.6).contains(&ratio),
            "{e:?} {ci:?}"
        );
    }
}

#[test]
fn the_snippet_loads_as_part_of_the_bridge_scenario() {
    let bridge = include_str!("../../../../../scenarios/bridge.toml");
    for (effect, th, unit) in [
        (Ceiling, CEILING, LengthUnit::Cm),
        (Ceiling, CEILING, LengthUnit::M),
        (Ground, GROUND, LengthUnit::Cm),
    ] {
        let f = fit(&synth(effect, th, 25, 0.015, &mut 9), effect, 200, 1).unwrap();
        let snippet = f.snippet(unit).unwrap();
        let scn =
            crate::Scenario::from_toml_str(&format!("{bridge}\n{snippet}"), "bridge+fit").unwrap();
        assert_eq!(scn.uncertainty.tau_rel, f.tau_rel());
        assert!(f.tau_rel() > 0.0 && f.tau_rel() < 0.5, "{}", f.tau_rel());
        if effect == Ceiling {
            assert_eq!(scn.aero.k2_unit, unit);
            for (got, e) in [scn.aero.k1, scn.aero.k2_m()].iter().zip(&f.params) {
                assert!(
                    (got - e.value).abs() < 0.1 * e.se,
                    "{got} vs {e:?}\n{snippet}"
                );
            }
        } else {
            assert_eq!(scn.aero, AeroConfig::default());
            assert!(snippet.contains("no key for c"), "{snippet}");
        }
    }
    // A fit that the scenario format refuses (k2 < 0) names the field.
    let f = fit(
        &synth(Ceiling, [6.0, -0.01], 25, 0.0, &mut 1),
        Ceiling,
        0,
        0,
    )
    .unwrap();
    assert!(
        matches!(f.snippet(LengthUnit::Cm), Err(FitError::Unusable { field, .. }) if field == "aero.k2")
    );
}
