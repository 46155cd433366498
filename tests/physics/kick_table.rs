//! The table's per-cell K, the refinement of loose cells, and the Galactic-centre response
//! per fixed-centre impulse, on small grids (`orbit::kick_table`, `report::kick_response`).

use erasure::orbit::kick_response::cell_statistics;
use erasure::report::kick_response::{REFINEMENT_ROUNDS, kick_response_report, spec};
use erasure::report::table_fold::{LOOSE_CELL_RELATIVE_ERROR, LOOSE_CELL_SHARE_LIMIT};

fn fiducial() -> erasure::scenario::Scenario {
    erasure::scenario::load(None).unwrap()
}

/// K = tau_lib/tau clamped to [min_crossing_times, crossing_times]: the largest K for a fast
/// cell, the smallest for one longer than a libration period, tau_lib/tau in between.
#[test]
fn a_cells_k_starts_the_read_out_within_a_libration_period() {
    let sp = spec(&fiducial()).unwrap();
    let tau_lib = sp.resonance.libration_period();
    assert_eq!(sp.cell_crossing_times(tau_lib / 1000.0, tau_lib), 40.0);
    assert_eq!(sp.cell_crossing_times(tau_lib, tau_lib), 2.0);
    assert_eq!(sp.cell_crossing_times(tau_lib / 10.0, tau_lib), 10.0);
    // tau of the slow cell the shipped table once read 4-9 libration periods late
    let tau = sp.crossing_time(1e10, 19.50391656409727, 206.85909053773892);
    let k = sp.cell_crossing_times(tau, tau_lib);
    assert!(k * tau <= tau_lib * (1.0 + 1e-12) && k < 40.0, "K = {k}");
}

/// On a small grid with few flybys per cell, every loose cell that carries more than 1% of a
/// frame's folded D_II ends at max_samples (or the rounds ran out); a refined cell keeps its
/// first flybys; and R'_GC is sum s_GC^2 / sum i_FC^2 of the cell's paired samples.
#[test]
fn loose_cells_are_refined_and_keep_their_first_flybys() {
    let set = |k: &str, v: i64| (k.to_string(), toml::Value::Integer(v));
    let s = fiducial()
        .with_overrides(&[
            set("kick_response.masses", 1),
            set("kick_response.impact_parameters", 2),
            set("kick_response.speeds", 2),
            set("kick_response.samples", 4),
            set("kick_response.max_samples", 16),
        ])
        .unwrap();
    let base = erasure::report::kick_response::kick_response(&s, &|| {}).unwrap();
    let grown = std::sync::atomic::AtomicU64::new(0);
    let r = kick_response_report(&s, &|| {}, &|n| {
        grown.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    let cells = &r.response.inertial.cells;
    let refined: Vec<usize> = (0..cells.len()).filter(|&c| cells[c].samples > 4).collect();
    assert_eq!(
        grown.into_inner() as usize,
        refined
            .iter()
            .map(|&c| 4 * (cells[c].samples - 4))
            .sum::<usize>()
    );
    for fold in [&r.fold.inertial, &r.fold.galactic_centre] {
        for c in fold.loose_above(LOOSE_CELL_SHARE_LIMIT) {
            assert!(c.relative_error > LOOSE_CELL_RELATIVE_ERROR);
            assert!(
                cells[c.index].samples == 16 || r.refinement_rounds == REFINEMENT_ROUNDS,
                "{c:?} left at {} flybys",
                cells[c.index].samples
            );
        }
    }
    for (f, fr) in [&r.response.inertial, &r.response.galactic_centre]
        .iter()
        .enumerate()
    {
        let before = if f == 0 {
            &base.inertial
        } else {
            &base.galactic_centre
        };
        for (c, samples) in fr.samples.iter().enumerate() {
            assert_eq!(&samples[..4], &before.samples[c][..], "frame {f} cell {c}");
        }
    }
    // R'_GC from the samples themselves
    for c in 0..cells.len() {
        let gc = &r.response.galactic_centre.samples[c];
        let fc = &r.response.inertial.samples[c];
        let num: f64 = gc.iter().map(|x| x.delta_i_sim.powi(2)).sum();
        let den: f64 = fc.iter().map(|x| x.delta_i_impulse_measured.powi(2)).sum();
        let got = r.response.galactic_centre.cells[c].response_per_fixed_impulse;
        assert!(
            ((got - num / den) / got).abs() < 1e-12,
            "cell {c}: {got} vs {}",
            num / den
        );
        // in the fixed-centre frame it is R itself
        let st = cell_statistics(fc);
        assert!(
            (r.response.inertial.cells[c].response_per_fixed_impulse - st.response).abs()
                <= 1e-15 * st.response
        );
    }
    assert!(
        !refined.is_empty(),
        "the grid refined nothing: the test has no power"
    );
}
