//! Rare events (`[rare_events]`, `montecarlo::rare`): the run conditioned on k
//! encounters of a rare class, recombined with Poisson weights, equals the unconditioned run; the
//! same recombination without removing the class from the ordinary process (double counting) is
//! rejected; the class's rate and conditional law are those of the full process; the section's
//! errors name their keys.
//!
//! The scenario (`SCENARIO`) is chosen so that the class matters and is common: a weak bar
//! (A = 5e-4, Delta I_half = 23.9 kpc km/s), subhaloes 1e8-1e10 M_sun within b_max = 40 kpc, 2 Gyr,
//! and the class M >= 3e9 M_sun within 20 kpc: lambda T = 2.06, and each class encounter raises
//! P(escape by 2 Gyr) by about 0.045 (0.46 at k = 0 to 0.76 at k = 7, measured with 1000 stars),
//! so double counting the class (lambda T extra class encounters on average) shifts the
//! recombination by about 0.09, against a combined standard error of about 0.009 at 4000 stars.

use erasure::montecarlo::encounter::EncounterSampler;
use erasure::montecarlo::hybrid::RunSampler;
use erasure::montecarlo::rare::{
    self, ClassSampler, PoissonWeights, RareAccumulator, RareClass, WithoutClass,
};
use erasure::montecarlo::summary::{RunSetup, RunSummary};
use erasure::report::rare::{RareEventsReport, rare_events, reduce};
use erasure::report::run::{run_scenario, setup};
use erasure::scenario::{RareEventsConfig, Scenario, parse};
use std::sync::OnceLock;

/// k sigma of every statistical check (5..6, so that a correct sampler passes for almost any seed).
const K_SIGMA: f64 = 5.0;

/// Stars per ensemble.
const STARS: u64 = 4000;

const SCENARIO: &str = r#"
seed = 7
[bar]
strength = 0.0005
[subhaloes]
mass_min_msun = 1e8
max_impact_parameter_kpc = 40.0
[ensemble]
duration_gyr = 2.0
output_interval_myr = 500
stars = 4000
[rare_events]
mass_min_msun = 3e9
impact_parameter_max_kpc = 20.0
k = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
"#;

struct Fixture {
    scenario: Scenario,
    setup: RunSetup,
    config: RareEventsConfig,
    /// The unconditioned run with another seed, so that it is independent of the conditioned
    /// ensembles (which share the stars' ordinary streams with a run of the same seed).
    unconditioned: RunSummary,
    report: RareEventsReport,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let scenario = parse(SCENARIO, "rare-test").expect("the test scenario");
        assert_eq!(scenario.ensemble.stars, STARS);
        let setup = setup(&scenario).unwrap();
        let config = scenario
            .rare_events
            .clone()
            .expect("a [rare_events] section");
        let other = setup_of(&scenario.with_seed(8));
        let unconditioned = run_scenario(&other, None, false, &|| {}).unwrap().summary;
        let report = rare_events(&setup, &config, &unconditioned, None, &|| {}).unwrap();
        Fixture {
            scenario,
            setup,
            config,
            unconditioned,
            report,
        }
    })
}

fn setup_of(s: &Scenario) -> RunSetup {
    setup(s).unwrap()
}

#[test]
fn recombination_equals_the_unconditioned_run() {
    // At every output time, |recombined - unconditioned| < 5 sigma_c + the truncation bound.
    // sigma_c^2 = sigma_r^2 + sigma_u^2: the two are independent (different seeds). sigma_u is the
    // binomial error of the unconditioned fraction, sqrt(p (1 - p) / N); sigma_r that of the
    // recombination sum_k w_k p_k, from the per-star Y_i = sum_k w_k E_i^k (the ensembles share
    // the stars' ordinary streams, so the p_k are correlated: `RareAccumulator::recombined`). The
    // truncation bound (the Poisson mass beyond k = 9, 3.6e-4) bounds the part not run.
    let f = fixture();
    let r = &f.report;
    assert!((r.expected_class_encounters - 2.056).abs() < 0.01, "{r:?}");
    assert!(r.truncation_bound < 1e-3);
    for (t, p) in f.unconditioned.series.iter().enumerate() {
        for (rec, rec_err, unc) in [
            (
                r.recombined_escaped_fraction[t],
                r.recombined_escaped_fraction_stderr[t].unwrap(),
                p.escaped,
            ),
            (
                r.recombined_untrapped_fraction[t],
                r.recombined_untrapped_fraction_stderr[t].unwrap(),
                p.untrapped,
            ),
        ] {
            let unc_err = unc.stderr.unwrap();
            let sigma = (rec_err.powi(2) + unc_err.powi(2)).sqrt();
            assert!(sigma > 0.0 && unc.value > 0.02, "t index {t}: {unc:?}");
            assert!(
                (rec - unc.value).abs() < K_SIGMA * sigma + r.truncation_bound,
                "t index {t}: recombined {rec} +- {rec_err}, unconditioned {} +- {}",
                unc.value,
                unc_err
            );
        }
    }
    // the class matters here: P(escape | k) rises with k (else the control below is toothless)
    let last = r.times_gyr.len() - 1;
    let (p0, p6) = (
        r.ensembles[0].escaped_fraction[last].unwrap(),
        r.ensembles[6].escaped_fraction[last].unwrap(),
    );
    assert!(p6 - p0 > 0.15, "P(escape | 0) = {p0}, P(escape | 6) = {p6}");
}

#[test]
fn double_counting_the_class_is_rejected() {
    // The control: the same conditioned ensembles on the ordinary process *without* the class
    // removed (each star meets lambda T = 2.06 class encounters on average besides its k forced
    // ones), recombined with the same weights, must differ from the unconditioned run by more
    // than the tolerance of the test above, at the last output time.
    let f = fixture();
    let sampler: RunSampler = f.setup.sampler();
    let class = ClassSampler::new(f.config.class, &f.setup.population, f.setup.exact_sampler());
    let acc = rare::run_conditioned(
        &f.setup.spec,
        &f.setup.dynamics(),
        &sampler,
        &class,
        &f.config.counts,
        0..STARS,
        None,
        &|| {},
    )
    .unwrap();
    let bad = reduce(&f.setup, &f.config, &acc, &f.unconditioned, None);
    let last = bad.times_gyr.len() - 1;
    let unc = f.unconditioned.series[last].escaped;
    let rec = bad.recombined_escaped_fraction[last];
    let sigma = (bad.recombined_escaped_fraction_stderr[last]
        .unwrap()
        .powi(2)
        + unc.stderr.unwrap().powi(2))
    .sqrt();
    assert!(
        (rec - unc.value).abs() > K_SIGMA * sigma + bad.truncation_bound,
        "double counting not detected: {rec} vs {} +- {sigma}",
        unc.value
    );
}

#[test]
fn the_class_rate_is_that_of_the_ordinary_process() {
    // lambda T (`RareClass::rate`) against the class encounters the ordinary process gives a star:
    // n events of the process (rate Gamma) hold a binomial number of class members with
    // p = lambda / Gamma, so the count per star over T, (count / n) Gamma T, must match lambda T
    // within 5 binomial sigma, sqrt(n p (1 - p)) / n Gamma T. Exact sampler: all encounters;
    // hybrid: its proposals (rate = proposal rate), of which the accepted strong ones in the class.
    let f = fixture();
    let class = f.config.class;
    let lambda = class.rate(&f.setup.population, f.setup.resonance.radius);
    let exact = f.setup.exact_sampler();
    let hybrid = f.setup.sampler();
    let mut rng = erasure::rng::auxiliary_stream(11, 0);
    let check = |name: &str, rate: f64, n: u64, count: usize| {
        let p = lambda / rate;
        let sigma = (n as f64 * p * (1.0 - p)).sqrt();
        assert!(
            (count as f64 - n as f64 * p).abs() < K_SIGMA * sigma,
            "{name}: {count} class events of {n}, expected {} +- {sigma}",
            n as f64 * p
        );
    };
    let n = 400_000;
    let count = (0..n)
        .filter(|_| class.contains(&exact.sample(&mut rng)))
        .count();
    check("exact", exact.rate(), n, count);
    let n = 100_000;
    let count = (0..n)
        .filter(|_| {
            hybrid
                .next_event(&mut rng)
                .is_some_and(|e| class.contains(&e))
        })
        .count();
    check("hybrid", hybrid.rate(), n, count);
    // and thinned, none is left
    let thinned = WithoutClass {
        inner: &exact,
        class,
    };
    assert!((0..10_000).all(|_| !class.contains(&thinned.sample(&mut rng))));
}

/// The two-sample Kolmogorov-Smirnov p-value (asymptotic, Stephens' correction).
fn ks_two_sample_p(a: &[f64], b: &[f64]) -> f64 {
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (n, m) = (a.len(), b.len());
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < n && j < m {
        let x = a[i].min(b[j]);
        while i < n && a[i] <= x {
            i += 1;
        }
        while j < m && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / n as f64 - j as f64 / m as f64).abs());
    }
    let ne = (n * m) as f64 / (n + m) as f64;
    let lambda = (ne.sqrt() + 0.12 + 0.11 / ne.sqrt()) * d;
    let mut p = 0.0;
    for k in 1..200 {
        let kf = k as f64;
        let term = 2.0 * (-1f64).powi(k - 1) * (-2.0 * kf * kf * lambda * lambda).exp();
        p += term;
        if term.abs() < 1e-16 {
            break;
        }
    }
    p.clamp(0.0, 1.0)
}

#[test]
fn forced_encounters_follow_the_class_law_of_the_full_process() {
    // The class law of `ClassSampler` (M restricted, u flux-weighted, Fisher direction, b uniform
    // on the annulus) against the class members of the exact sampler's full process: two-sample
    // KS on M, |b| and Delta I at p > 1e-6 (with ~10^4 per sample, a shift of the CDF by about
    // 0.035 is detected). Control: the same draws with b on the whole disc (b_min ignored) are
    // rejected on |b| (the disc puts (20/60)^2 = 11% of its points below the annulus: a CDF shift of
    // 0.11). The annulus 20 <= b < 60 kpc (of b_max = 210 kpc) and M >= 1e9 M_sun in a
    // population starting at 1e9, so that 7% of the full process is in the class.
    let s = parse(
        "[subhaloes]\nmass_min_msun = 1e9\n[ensemble]\nsampler = \"exact\"\n",
        "law-test",
    )
    .unwrap();
    let setup = setup(&s).unwrap();
    let exact = setup.exact_sampler();
    let class = RareClass {
        mass_min: 1e9,
        mass_max: 1e10,
        impact_min: 20.0,
        impact_max: 60.0,
    };
    let mut rng = erasure::rng::auxiliary_stream(12, 0);
    let full: Vec<_> = (0..150_000)
        .map(|_| exact.sample(&mut rng))
        .filter(|e| class.contains(e))
        .collect();
    assert!(full.len() > 10_000);
    let forced = ClassSampler::new(class, &setup.population, exact.clone());
    let drawn: Vec<_> = (0..full.len()).map(|_| forced.sample(&mut rng)).collect();
    assert!(drawn.iter().all(|e| class.contains(e)));
    let col = |v: &[erasure::montecarlo::encounter::Encounter], f: fn(&_) -> f64| -> Vec<f64> {
        v.iter().map(f).collect()
    };
    type Field = fn(&erasure::montecarlo::encounter::Encounter) -> f64;
    let fields: [(&str, Field); 4] = [
        ("mass", |e| e.mass),
        ("impact parameter", |e| e.impact_parameter),
        ("speed", |e| e.speed),
        ("delta_i", |e| e.delta_i),
    ];
    for (name, f) in fields {
        let p = ks_two_sample_p(&col(&full, f), &col(&drawn, f));
        assert!(p > 1e-6, "{name}: KS p = {p}");
    }
    let disc = ClassSampler::new(
        RareClass {
            impact_min: 0.0,
            ..class
        },
        &setup.population,
        exact,
    );
    let wrong: Vec<_> = (0..full.len()).map(|_| disc.sample(&mut rng)).collect();
    let p = ks_two_sample_p(
        &col(&full, |e| e.impact_parameter),
        &col(&wrong, |e| e.impact_parameter),
    );
    assert!(
        p < 1e-6,
        "the control (b on the whole disc) passed: p = {p}"
    );
    // the forced times: k uniform times on [0, T), from the class stream of (seed, star, k)
    let t = setup.spec.duration;
    let times: Vec<f64> = (0..2000)
        .flat_map(|star| forced.forced(3, star, 5, t))
        .map(|(time, _)| time / t)
        .collect();
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    let sigma = (1.0 / 12.0 / times.len() as f64).sqrt();
    assert!(
        (mean - 0.5).abs() < K_SIGMA * sigma,
        "mean time / T = {mean}"
    );
    assert!(times.iter().all(|&x| (0.0..1.0).contains(&x)));
    assert_eq!(forced.forced(3, 17, 4, t), forced.forced(3, 17, 4, t));
    assert_ne!(
        forced.forced(3, 17, 4, t)[..1],
        forced.forced(3, 18, 4, t)[..1]
    );
}

#[test]
fn conditioned_ensembles_are_bit_identical_for_any_thread_count_and_merge() {
    let f = fixture();
    let sampler = f.setup.sampler();
    let class = ClassSampler::new(f.config.class, &f.setup.population, f.setup.exact_sampler());
    let run = |range: std::ops::Range<u64>, threads| -> RareAccumulator {
        rare::run_range(
            &f.setup.spec,
            &f.setup.dynamics(),
            &sampler,
            &class,
            &[0, 2],
            range,
            Some(threads),
            &|| {},
        )
        .unwrap()
    };
    let one = run(0..120, 1);
    assert_eq!(one, run(0..120, 2));
    let mut a = run(0..50, 2);
    a.merge(&run(50..120, 1)).unwrap();
    assert_eq!(one, a);
    assert!(a.clone().merge(&run(60..70, 1)).is_err());
}

#[test]
fn poisson_weights_and_the_truncation_bound() {
    let w = PoissonWeights::new(2.0, &[0, 1, 2, 3]);
    let e = (-2.0f64).exp();
    for (k, (&got, want)) in w
        .weights
        .iter()
        .zip([e, 2.0 * e, 2.0 * e, 4.0 / 3.0 * e])
        .enumerate()
    {
        assert!((got - want).abs() < 1e-14, "k = {k}: {got} vs {want}");
    }
    assert!((w.missing - (1.0 - 19.0 / 3.0 * e)).abs() < 1e-14);
    // a gap counts as missing mass
    let gap = PoissonWeights::new(2.0, &[0, 2, 3]);
    assert!((gap.missing - (w.missing + 2.0 * e)).abs() < 1e-14);
}

fn error_of(text: &str) -> String {
    match parse(text, "bad.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_rare_event_keys_are_refused_naming_the_key() {
    let exact = "[ensemble]\nsampler = \"exact\"\n[rare_events]\n";
    for (extra, key, says) in [
        (
            "mass_min_msun = 1e4",
            "rare_events.mass_min_msun",
            "[1e5, 1e10)",
        ),
        (
            "mass_min_msun = 1e9\nmass_max_msun = 1e8",
            "rare_events.mass_max_msun",
            "(1e9, 1e10]",
        ),
        (
            "impact_parameter_max_kpc = 300",
            "rare_events.impact_parameter_max_kpc",
            "subhaloes.max_impact_parameter_kpc = 210",
        ),
        (
            "impact_parameter_min_kpc = 6",
            "rare_events.impact_parameter_min_kpc",
            "[0, rare_events.impact_parameter_max_kpc = 5)",
        ),
        ("k = [2, 1]", "rare_events.k", "increasing"),
        ("k = []", "rare_events.k", "a list of 1 to 64"),
    ] {
        let message = error_of(&format!("{exact}{extra}\n"));
        assert!(
            message.contains(&format!("key `{key}`")) && message.contains(says),
            "{extra}: {message}"
        );
    }
    let unknown = error_of("[rare_events]\nb_max_kpc = 5\n");
    assert!(unknown.contains("rare_events.b_max_kpc"), "{unknown}");
    // The hybrid at its default limit leaves fast 1e9 M_sun subhaloes to its weak sums: refused,
    // naming the limit and the largest one that would hold.
    let hybrid = error_of("[rare_events]\nmass_min_msun = 1e9\n");
    assert!(
        hybrid.contains("key `ensemble.weak_kick_limit` = 0.02")
            && hybrid.contains("[rare_events]")
            && hybrid.contains("weak_kick_limit <= 6.94"),
        "{hybrid}"
    );
    assert!(parse("[ensemble]\nweak_kick_limit = 0.005\n[rare_events]\n", "ok").is_ok());
}

#[test]
fn an_absent_section_stays_absent_and_an_override_adds_it() {
    let plain = parse("", "plain").unwrap();
    assert!(plain.rare_events.is_none());
    assert!(!plain.resolved_toml().contains("rare_events"));
    assert!(plain.resolved_json().get("rare_events").is_none());
    let s = parse("[ensemble]\nsampler = \"exact\"\n", "exact").unwrap();
    let with = s
        .with_override(
            "rare_events.k",
            toml::Value::Array(vec![toml::Value::Integer(0), toml::Value::Integer(1)]),
        )
        .unwrap();
    let config = with.rare_events.as_ref().unwrap();
    assert_eq!(config.counts, vec![0, 1]);
    assert_eq!(config.class.mass_max, 1e10); // follows subhaloes.mass_max_msun
    let toml = with.resolved_toml();
    assert!(toml.contains("[rare_events]") && toml.contains("mass_min_msun = 1000000000.0"));
    // the resolved record parses back to the same scenario
    let back = parse(&toml, "exact").unwrap();
    assert_eq!(back.rare_events, with.rare_events);
}

#[test]
fn the_report_carries_the_scenario_class() {
    let f = fixture();
    let r = &f.report;
    assert_eq!(r.mass_min_msun, 3e9);
    assert_eq!(r.impact_parameter_max_kpc, 20.0);
    assert_eq!(r.ensembles.len(), 10);
    assert_eq!(r.stars_per_ensemble, STARS);
    assert!(f.scenario.resolved_toml().contains("[rare_events]"));
    // the forced encounters are counted: k more per star than an ordinary star meets (the
    // ordinary count, Poisson with mean ~156 here, differs between ensembles only where a forced
    // kick's escape stops the weak walk's crossing draws and so shifts the stream)
    let e0 = r.ensembles[0].encounters_per_star;
    for e in &r.ensembles {
        let shift = e.encounters_per_star - e0 - e.k as f64;
        assert!(shift.abs() < 1.0, "{e:?}");
    }
}

#[test]
fn the_run_file_holds_the_rare_event_group_with_units() {
    use hdf5::types::VarLenUnicode;
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rare.h5");
    // no child may be forked while the file is open here (`common::opening_in_process`)
    let _guard = crate::common::opening_in_process();
    erasure::output::hdf5::write_run_with_rare_events(
        &path,
        &f.unconditioned,
        None,
        &f.scenario.resolved_toml(),
        Some(&f.report),
    )
    .unwrap();
    let file = hdf5::File::open(&path).unwrap();
    let g = file.group("rare_events").unwrap();
    let names = g.member_names().unwrap();
    assert!(names.len() >= 25, "{names:?}");
    for name in &names {
        let ds = g.dataset(name).unwrap();
        let u: VarLenUnicode = ds.attr("units").unwrap().read_scalar().unwrap();
        assert!(!u.as_str().is_empty(), "{name}");
    }
    let k: Vec<u64> = g.dataset("k").unwrap().read_raw().unwrap();
    assert_eq!(k, f.config.counts);
    let escaped = g.dataset("escaped_fraction").unwrap();
    assert_eq!(escaped.shape(), vec![10, f.report.times_gyr.len()]);
    let values: Vec<f64> = escaped.read_raw().unwrap();
    assert_eq!(
        values[3 * f.report.times_gyr.len()],
        f.report.ensembles[3].escaped_fraction[0].unwrap()
    );
    let ci = g.dataset("escaped_fraction_ci68").unwrap();
    assert_eq!(ci.shape(), vec![10, f.report.times_gyr.len(), 2]);
    let rec: Vec<f64> = g
        .dataset("recombined_escaped_fraction")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(rec, f.report.recombined_escaped_fraction);
    // the ordinary groups are there as in a run without the section
    assert!(file.group("time_series").is_ok() && file.group("mass_bins").is_ok());
    drop(file);
}

#[test]
fn the_json_and_table_views_carry_the_report() {
    let f = fixture();
    let value = serde_json::to_value(&f.report).unwrap();
    assert_eq!(
        value["expected_class_encounters"],
        f.report.expected_class_encounters
    );
    assert_eq!(value["ensembles"][2]["k"], 2);
    assert_eq!(
        value["ensembles"][0]["escaped_fraction_ci68"][0]
            .as_array()
            .map(Vec::len),
        Some(2)
    );
    let table = erasure::output::rare_events::table(&f.report);
    assert!(table.contains("lambda T = 2.0559") && table.contains("P(escape|k) [68% CI]"));
    assert_eq!(table.lines().count(), 2 + 10 + 2 + f.report.times_gyr.len());
}

#[test]
fn a_scan_refuses_a_scenario_with_rare_events_rather_than_drop_the_section() {
    use erasure::report::scan::{ScanAxis, ScanDefinition, ScanError, plan};
    let axis = |key: &str, values: Vec<toml::Value>| ScanAxis {
        key: key.into(),
        values,
    };
    let stars = vec![toml::Value::Integer(2), toml::Value::Integer(3)];
    // the exact sampler, so that the section is valid (the hybrid's limit is another test's)
    let plain = parse(
        "[ensemble]\nsampler = \"exact\"\nstars = 2\nduration_gyr = 0.1\n",
        "plain",
    )
    .unwrap();
    // the control: the same scan without the section plans
    let def = ScanDefinition::new(vec![axis("ensemble.stars", stars.clone())]).unwrap();
    assert!(plan(&plain, def).is_ok());
    // the section in the base scenario, or added by one point's override
    let with = plain
        .with_override(
            "rare_events.k",
            toml::Value::Array(vec![toml::Value::Integer(1)]),
        )
        .unwrap();
    let def = ScanDefinition::new(vec![axis("ensemble.stars", stars)]).unwrap();
    let err = plan(&with, def).err().expect("refused");
    assert!(
        matches!(err, ScanError::RareEvents { index: 0, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("[rare_events]"), "{err}");
    let k = |n| toml::Value::Array(vec![toml::Value::Integer(n)]);
    let def = ScanDefinition::new(vec![axis("rare_events.k", vec![k(1), k(2)])]).unwrap();
    let err = plan(&plain, def).err().expect("refused");
    assert!(
        matches!(err, ScanError::RareEvents { index: 0, .. }),
        "{err}"
    );
}

#[test]
fn a_checkpointed_run_refuses_rare_events_rather_than_drop_them() {
    let dir = tempfile::tempdir().unwrap();
    // the exact sampler: the hybrid's strong set need not hold the class (that refusal is
    // another test's), so the only thing refused here is the combination
    let scenario = "[ensemble]\nsampler = \"exact\"\nstars = 2\nduration_gyr = 0.1\noutput_interval_myr = 50\n";
    std::fs::write(dir.path().join("plain.toml"), scenario).unwrap();
    std::fs::write(
        dir.path().join("rare.toml"),
        format!("{scenario}[rare_events]\nk = [0, 1]\nmass_min_msun = 1e9\n"),
    )
    .unwrap();
    let run = |file: &str, ck: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_erasure"))
            .current_dir(dir.path())
            .args([
                "run",
                file,
                "--checkpoint",
                ck,
                "--checkpoint-every-gyr",
                "0.05",
            ])
            .output()
            .unwrap()
    };
    // the control: without the section the checkpointed run goes through
    let out = run("plain.toml", "plain.h5");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = run("rare.toml", "rare.h5");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--checkpoint") && err.contains("[rare_events]"),
        "{err}"
    );
    assert!(!dir.path().join("rare.h5").exists());
}
