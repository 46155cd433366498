//! Every analytic number the paper states, beside the program's value, with the cause of each
//! disagreement. Run with
//!
//!     cargo run --release --example paper_analytic
//!
//! (about a second after the build). See validation/README.md for how to read the output.
//! Every variant below (bar normalisation, m0, P(r) normalisation, density scale, WDM, f_s,
//! Hernquist, and the Ferrers bars of docs/design.md 2.6) is built from the fiducial scenario by
//! overrides (`Scenario::with_overrides`, as `--set` does) and computed here; nothing is copied
//! by hand.

use erasure::diffusion::{diffusion_coefficient, diffusion_strength, diffusion_time};
use erasure::output::table::{Table, bar_comparison_text};
use erasure::report::analytic::{bar_comparison, half_width_ratios};
use erasure::report::format::number;
use erasure::report::paper::{BAR_AGE_GYR, TABLE1_HALF_WIDTH_RATIOS};
use erasure::scenario::{Scenario, parse, parse_assignment};
use erasure::units;

/// The fiducial model with `overrides`, each `(section, key, TOML value)`, applied as
/// `erasure --set section.key=value` does (`Scenario::with_overrides`, validated as a file is).
fn scenario(overrides: &[(&str, &str, &str)]) -> Scenario {
    let overrides: Vec<_> = overrides
        .iter()
        .map(|(section, key, value)| {
            parse_assignment(&format!("{section}.{key}={value}")).expect("KEY=VALUE")
        })
        .collect();
    // An empty file (every key its default, the fiducial model), not `scenarios/fiducial.toml`:
    // that file writes every key, so a default that follows another key (the Hernquist r_8 =
    // 1.05 kpc follows `profile`) would stay at the file's value.
    parse("", "<paper_analytic variant>")
        .expect("the defaults are valid")
        .with_overrides(&overrides)
        .unwrap_or_else(|e| panic!("variant {overrides:?} is invalid: {e}"))
}

/// D_II(<m_max), kpc^2 (km/s)^2 per Gyr.
fn d_ii(s: &Scenario, m_max: f64) -> f64 {
    let res = s.resonance().expect("validated at load");
    units::per_time_unit_to_per_gyr(diffusion_coefficient(&res, &s.population(), m_max))
}

/// t_diff(<m_max), Gyr.
fn t_diff(s: &Scenario, m_max: f64) -> f64 {
    let res = s.resonance().expect("validated at load");
    let d = diffusion_coefficient(&res, &s.population(), m_max);
    units::to_gyr(diffusion_time(res.half_width(), d))
}

/// Delta(<m_max) = (4/pi) tau_lib / t_diff.
fn delta(s: &Scenario, m_max: f64) -> f64 {
    let res = s.resonance().expect("validated at load");
    diffusion_strength(res.libration_period(), units::from_gyr(t_diff(s, m_max)))
}

/// The upper mass M at which t_diff(<M) falls to the bar age, or None if it stays above it up to
/// mass_max: the library's one definition (`report::analytic::erasure_mass`, also the JSON
/// `erasure_mass_msun` of `erasure analytic`).
fn erasure_mass(s: &Scenario) -> Option<f64> {
    let res = s.resonance().expect("validated at load");
    erasure::report::analytic::erasure_mass(&res, &s.population(), units::from_gyr(BAR_AGE_GYR))
}

fn gyr(t: f64) -> String {
    format!("{} Gyr", number(t, 3))
}

fn msun(m: Option<f64>) -> String {
    m.map_or("none (> 1e10)".to_string(), |m| {
        format!("{} M_sun", number(m, 2))
    })
}

fn yes(ok: bool) -> &'static str {
    if ok { "yes" } else { "NO" }
}

/// The paper's headline for CDM (sec:discussion): insensitive to subhaloes up to ~1e7 M_sun
/// (t_diff(<1e7) above the bar age) and erased once those above ~1e8 M_sun count (t_diff
/// reaches the bar age within a half decade of 1e8 M_sun).
fn reproduces_headline(s: &Scenario) -> bool {
    let band = 10f64.sqrt();
    t_diff(s, 1e7) > BAR_AGE_GYR
        && erasure_mass(s).is_some_and(|m| m > 1e8 / band && m < 1e8 * band)
}

fn main() {
    erasure::provenance::record_git_commit(env!("ERASURE_GIT_COMMIT"));
    let fiducial = scenario(&[]);
    let printed_bar = [("bar", "normalisation", "\"as_printed\"")];
    let printed_m0 = [("subhaloes", "mass_function_pivot_msun", "2.25e7")];
    let all_space = [("subhaloes", "radial_normalisation", "\"all_space\"")];
    let with = |parts: &[&[(&'static str, &'static str, &'static str)]]| -> Scenario {
        scenario(&parts.concat())
    };

    println!(
        "Paper numbers against erasure {} ({})\n",
        erasure::provenance::VERSION,
        erasure::provenance::git_commit()
    );

    // 1. The impact-parameter constants (sec:many_subhaloes, Appendix A).
    let b_max = fiducial.subhaloes.max_impact_parameter;
    let constant = |r8: f64| (b_max * b_max / (r8 * r8 * 1e-8)).ln() - 1.0;
    let hernquist_paper = scenario(&[("subhaloes", "scale_radius_at_1e8_kpc", "1.05")]);
    let hernquist_exact = scenario(&[("subhaloes", "profile", "\"hernquist\"")]);
    let full_form_plus_ln_m =
        |s: &Scenario| s.population().profile.impact_integral(1e8, b_max) + 1e8f64.ln();
    let mut t = Table::new(&["quantity", "paper", "program", "agrees", "note"])
        .titled("1. Impact-parameter integral B(M) = B_0 - ln(M / M_sun) (b_max = 210 kpc)");
    for (name, paper, value, note) in [
        (
            "B_P = ln(b_max^2/kappa) - 1, r_8 = 1.62 kpc",
            27.15,
            constant(1.62),
            "b_max >> r_s limit",
        ),
        (
            "B_H, r_8 = 1.05 kpc (Appendix A)",
            28.02,
            constant(1.05),
            "b_max >> r_s limit",
        ),
        (
            "B_P from the full B(1e8) + ln 1e8",
            27.15,
            full_form_plus_ln_m(&fiducial),
            "full form, as D_II uses",
        ),
        (
            "B_H from the full Plummer B(1e8) + ln 1e8",
            28.02,
            full_form_plus_ln_m(&hernquist_paper),
            "the paper's Hernquist: Plummer kick",
        ),
        (
            "exact Hernquist B(1e8) + ln 1e8",
            f64::NAN,
            full_form_plus_ln_m(&hernquist_exact),
            "exact straight-line impulse (new)",
        ),
    ] {
        let agrees = if paper.is_nan() {
            "-"
        } else {
            yes((value - paper).abs() <= 0.005 + 1e-9)
        };
        let paper = if paper.is_nan() {
            "-".to_string()
        } else {
            format!("{paper:.2}")
        };
        t.push_row([
            name.to_string(),
            paper,
            format!("{value:.4}"),
            agrees.to_string(),
            note.to_string(),
        ]);
    }
    println!("{t}");

    // 2. Table tab:resonances.
    let mut t = Table::new(&[
        "Omega_p [km/s/kpc]",
        "resonance",
        "r_res [kpc]",
        "paper",
        "program",
        "agrees (2 digits)",
    ])
    .titled("2. Table tab:resonances: Delta I_half / Delta I_CR (any bar normalisation)");
    for (pattern_speed, printed) in TABLE1_HALF_WIDTH_RATIOS {
        let s = scenario(&[(
            "bar",
            "pattern_speed_km_s_kpc",
            &format!("{pattern_speed:.1}"),
        )]);
        for (h, p) in half_width_ratios(&s)
            .expect("Table 1 resonances exist")
            .iter()
            .zip(printed)
        {
            let ok = (h.ratio - p).abs() <= 0.005 + 1e-9;
            let verdict = if ok {
                "yes"
            } else {
                "NO: rounds to a different value (table slip?)"
            };
            t.push_row([
                number(pattern_speed, 2),
                h.resonance.to_string(),
                number(h.radius_kpc, 4),
                format!("{p:.2}"),
                format!("{:.4}", h.ratio),
                verdict.to_string(),
            ]);
        }
    }
    println!("{t}");

    // 3. The fiducial resonance under both bar normalisations (the paper states no numbers; shown
    // because every t_diff below follows from them).
    let printed = with(&[&printed_bar]);
    let mut t = Table::new(&["quantity", "corotation bar", "as_printed bar", "unit"])
        .titled("3. Co-rotation resonance of the fiducial model (Omega_p = 35 km/s/kpc, A = 0.02, r_b = 1.6 kpc)");
    let (a, b) = (
        erasure::report::analytic(&fiducial).unwrap(),
        erasure::report::analytic(&printed).unwrap(),
    );
    for (name, x, y, unit) in [
        (
            "r_res (flat curve)",
            a.resonance.radius_kpc,
            b.resonance.radius_kpc,
            "kpc",
        ),
        (
            "r_res (exact root)",
            a.resonance.radius_exact_kpc,
            b.resonance.radius_exact_kpc,
            "kpc",
        ),
        (
            "|alpha|",
            a.resonance.alpha_per_kpc2,
            b.resonance.alpha_per_kpc2,
            "kpc^-2",
        ),
        (
            "epsilon",
            a.resonance.epsilon_km2_s2,
            b.resonance.epsilon_km2_s2,
            "(km/s)^2",
        ),
        (
            "Delta I_half",
            a.resonance.half_width_kpc_km_s,
            b.resonance.half_width_kpc_km_s,
            "kpc km/s",
        ),
        (
            "tau_lib",
            a.resonance.libration_period_gyr,
            b.resonance.libration_period_gyr,
            "Gyr",
        ),
    ] {
        t.push_row([
            name.to_string(),
            number(x, 4),
            number(y, 4),
            unit.to_string(),
        ]);
    }
    println!("{t}");

    // 4. The D_II-based statements of sec:discussion under each reading of the paper.
    type Overrides = Vec<(&'static str, &'static str, &'static str)>;
    let variants: Vec<(&str, Overrides)> = vec![
        (
            "corotation bar, m0 = 2.52e7, P within r200 (fiducial)",
            vec![],
        ),
        ("corotation bar, m0 = 2.25e7 (printed)", printed_m0.to_vec()),
        ("corotation bar, P over all space", all_space.to_vec()),
        (
            "corotation bar, m0 = 2.25e7, P over all space",
            [&printed_m0[..], &all_space].concat(),
        ),
        ("as_printed bar", printed_bar.to_vec()),
        (
            "as_printed bar, m0 = 2.25e7",
            [&printed_bar[..], &printed_m0].concat(),
        ),
        (
            "as_printed bar, P over all space",
            [&printed_bar[..], &all_space].concat(),
        ),
        (
            "as_printed bar, m0 = 2.25e7, P over all space",
            [&printed_bar[..], &printed_m0, &all_space].concat(),
        ),
    ];
    let scaled = |overrides: &Overrides, factor: &'static str| {
        scenario(
            &[
                overrides.clone(),
                vec![("subhaloes", "density_scale", factor)],
            ]
            .concat(),
        )
    };
    let mut t = Table::new(&[
        "variant (CDM)",
        "t_diff(<1e7)",
        "t_diff(<1e8)",
        "t_diff(<1e10)",
        "t_diff = 8 Gyr at M",
        "x1/3: at M",
        "x1/6: at M",
        "Delta(<1e8)",
        "Delta(<1e10)",
        "headline?",
    ])
    .titled("4. CDM diffusion against the 8 Gyr bar age, per reading of the paper (t_diff in Gyr; M in M_sun)");
    for (name, overrides) in &variants {
        let s = &scenario(overrides);
        t.push_row([
            name.to_string(),
            number(t_diff(s, 1e7), 3),
            number(t_diff(s, 1e8), 3),
            number(t_diff(s, 1e10), 3),
            msun(erasure_mass(s)),
            msun(erasure_mass(&scaled(overrides, "0.3333333333333333"))),
            msun(erasure_mass(&scaled(overrides, "0.16666666666666666"))),
            number(delta(s, 1e8), 3),
            number(delta(s, 1e10), 3),
            yes(reproduces_headline(s)).to_string(),
        ]);
    }
    println!("{t}");
    println!(
        "  headline? = t_diff(<1e7) > 8 Gyr and t_diff reaches 8 Gyr within a half decade of 1e8 M_sun.\n  \
         The paper: CDM insensitive up to ~1e7, erased above ~1e8 M_sun; density x1/3 and x1/6 keep\n  \
         t_diff above 8 Gyr up to 1e8 and 1e9 M_sun; Delta ~ 0.1-10 below 1e8, diffusion dominating above.\n"
    );

    // 5. Trends with the dark-matter model and the subhalo structure (ratios: bar-independent).
    let d10 = d_ii(&fiducial, 1e10);
    let mut t = Table::new(&["statement (paper)", "quantity", "program", "holds"])
        .titled("5. Trends (ratios of D_II or t_diff: independent of the bar normalisation)");
    for kev in ["3.0", "5.0"] {
        let wdm = scenario(&[("subhaloes", "wdm_mass_kev", kev)]);
        let ratios: Vec<f64> = [1e6, 1e8, 1e10]
            .iter()
            .map(|&m| t_diff(&wdm, m) / t_diff(&fiducial, m))
            .collect();
        t.push_row([
            format!("WDM {kev} keV raises t_diff at low mass"),
            "t_diff WDM/CDM at <1e6, <1e8, <1e10".to_string(),
            ratios
                .iter()
                .map(|r| number(*r, 3))
                .collect::<Vec<_>>()
                .join(", "),
            yes(ratios[0] > ratios[1] && ratios[1] > ratios[2] && ratios[2] >= 1.0).to_string(),
        ]);
    }
    for (label, s) in [
        (
            "Hernquist (paper: Plummer kick, r_8 = 1.05)",
            &hernquist_paper,
        ),
        ("Hernquist (exact impulse, r_8 = 1.05)", &hernquist_exact),
    ] {
        // "Minimal" is read off the paper's log-scaled figure; no threshold is implied, so the
        // factor is shown and left to the reader.
        let r = d_ii(s, 1e10) / d10;
        t.push_row([
            format!("{label}: differs minimally"),
            "D_II(<1e10) / Plummer".to_string(),
            number(r, 4),
            format!("a factor {}", number(r, 3)),
        ]);
    }
    let mut previous = d10;
    for fs in ["0.5", "0.3", "0.1"] {
        let r = d_ii(&scenario(&[("subhaloes", "scale_radius_factor", fs)]), 1e10);
        t.push_row([
            format!("f_s = {fs}: smaller f_s, larger D"),
            "D_II(<1e10) / (f_s = 1)".to_string(),
            number(r / d10, 4),
            yes(r > previous).to_string(),
        ]);
        previous = r;
    }
    let m0_ratio = d_ii(&with(&[&printed_m0]), 1e10) / d10;
    t.push_row([
        "m0 = 2.25e7 (printed) vs 2.52e7 (Aquarius)".to_string(),
        "D_II ratio, = (2.25/2.52)^1.9".to_string(),
        number(m0_ratio, 4),
        yes((m0_ratio - (2.25f64 / 2.52).powf(1.9)).abs() < 1e-9).to_string(),
    ]);
    let p_ratio = fiducial.population().radial.density(a.resonance.radius_kpc)
        / with(&[&all_space])
            .population()
            .radial
            .density(a.resonance.radius_kpc);
    t.push_row([
        "P(r) normalised within r200 vs all space".to_string(),
        "P(r_CR) ratio".to_string(),
        number(p_ratio, 4),
        "-".to_string(),
    ]);
    let rms7 = a
        .cumulative
        .iter()
        .find(|c| c.mass_max_msun == 1e7)
        .map(|c| c.delta_i_rms_8gyr_kpc_km_s);
    let rms7_printed = b
        .cumulative
        .iter()
        .find(|c| c.mass_max_msun == 1e7)
        .map(|c| c.delta_i_rms_8gyr_kpc_km_s);
    if let (Some(x), Some(y)) = (rms7, rms7_printed) {
        t.push_row([
            "insensitive up to ~1e7 (Delta I_rms(8 Gyr) < Delta I_half)".to_string(),
            "Delta I_rms(<1e7)/Delta I_half: corotation, as_printed".to_string(),
            format!(
                "{}, {}",
                number(x / a.resonance.half_width_kpc_km_s, 3),
                number(y / b.resonance.half_width_kpc_km_s, 3)
            ),
            format!(
                "{}, {}",
                yes(x < a.resonance.half_width_kpc_km_s),
                yes(y < b.resonance.half_width_kpc_km_s)
            ),
        ]);
    }
    println!("{t}");

    // 6. Bar properties (sec:discussion, "Impact of bar properties", and the conclusions): the
    // half-width grows with the pattern speed, shrinks with the bar length, grows with the
    // strength. With the corotation normalisation |Phi_b(r_CR)| = A v0^2/2 whatever r_b and
    // Omega_p, so Delta I_half(CR) = v0^2 sqrt(A/2) / Omega_p: only (c) can hold.
    let mut t = Table::new(&[
        "change (paper's direction of Delta I_half)",
        "corotation bar: ratio",
        "holds",
        "as_printed bar: ratio",
        "holds",
    ])
    .titled("6. Bar properties: Delta I_half(CR) after / before the change");
    for (label, key, before, after, grows) in [
        (
            "Omega_p 35 -> 45 km/s/kpc (paper: increases)",
            "pattern_speed_km_s_kpc",
            "35.0",
            "45.0",
            true,
        ),
        (
            "r_b 1.6 -> 2.0 kpc (paper: decreases)",
            "scale_length_kpc",
            "1.6",
            "2.0",
            false,
        ),
        (
            "A 0.02 -> 0.04 (paper: increases)",
            "strength",
            "0.02",
            "0.04",
            true,
        ),
    ] {
        let mut row = vec![label.to_string()];
        for normalisation in ["\"corotation\"", "\"as_printed\""] {
            let half_width = |value: &str| {
                let s = scenario(&[("bar", "normalisation", normalisation), ("bar", key, value)]);
                s.resonance().expect("co-rotation exists").half_width()
            };
            let ratio = half_width(after) / half_width(before);
            row.push(number(ratio, 4));
            row.push(yes(if grows { ratio > 1.0 } else { ratio < 1.0 }).to_string());
        }
        t.push_row(row);
    }
    println!("{t}");

    // 7. The bars side by side (docs/design.md 2.6): the fiducial galaxy, co-rotation and
    // CDM subhaloes with each bar; only r_res and epsilon (and so alpha, Delta I_half, tau_lib,
    // D_II through r_res) change.
    println!(
        "7. The bars side by side (docs/design.md 2.6): fiducial halo, co-rotation, CDM subhaloes"
    );
    println!("{}", bar_comparison_text(&bar_comparison(&fiducial)));
    let ferrers = scenario(&[("bar", "model", "\"ferrers\"")]);
    println!(
        "  With the authors' simulation bar (Ferrers, model = \"ferrers\"): t_diff(<1e7) = {}, \
         t_diff(<1e8) = {}, t_diff(<1e10) = {}; t_diff reaches the bar age at M = {}.\n",
        gyr(t_diff(&ferrers, 1e7)),
        gyr(t_diff(&ferrers, 1e8)),
        gyr(t_diff(&ferrers, 1e10)),
        msun(erasure_mass(&ferrers))
    );

    // 8. The verdict, computed.
    let t10 = t_diff(&fiducial, 1e10);
    println!("8. Verdict");
    println!(
        "  With the consistent (corotation) bar, CDM t_diff(<1e10 M_sun) = {} {} the {BAR_AGE_GYR} Gyr bar age:",
        gyr(t10),
        if t10 > BAR_AGE_GYR {
            "exceeds"
        } else {
            "is below"
        }
    );
    println!(
        "  {}",
        if t10 > BAR_AGE_GYR {
            "the paper's own formulae do NOT predict that CDM subhaloes erase the co-rotation resonance."
        } else {
            "CDM subhaloes erase the co-rotation resonance within the bar's age."
        }
    );
    let reproducing: Vec<&str> = variants
        .iter()
        .filter(|(_, overrides)| reproduces_headline(&scenario(overrides)))
        .map(|(name, _)| *name)
        .collect();
    if reproducing.is_empty() {
        println!("  No reading above reproduces the paper's headline.");
    } else {
        println!(
            "  The headline (insensitive to ~1e7, erased above ~1e8 M_sun) is reproduced by: {}.",
            reproducing.join("; ")
        );
    }
}
