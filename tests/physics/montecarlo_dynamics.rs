//! The star machinery: first passage, stepping, energy conservation, determinism and restarts.
//!
//! Where a test checks the machinery rather than the subhalo physics it uses a Gaussian kick
//! process (`GaussianKicks`) through the same `EncounterSampler` boundary as the exact sampler:
//! its D = Gamma sigma^2 / 2 is known exactly and its kicks have no heavy tail.

use erasure::diffusion::free_diffusion_survival;
use erasure::montecarlo::checkpoint::{RunState, epoch_ends};
use erasure::montecarlo::encounter::{ExactSampler, GaussianKicks};
use erasure::montecarlo::ensemble::{self, EnsembleSpec, StarRecord};
use erasure::montecarlo::star::{Initial, Mode, StarDynamics, StarState};
use erasure::montecarlo::statistics::time_series;
use erasure::montecarlo::summary::Predictions;
use erasure::resonance::Pendulum;
use erasure::subhalo::KickFrame;
use erasure::units;

fn dynamics(mode: Mode, pendulum: Pendulum, steps_per_libration: f64) -> StarDynamics {
    StarDynamics {
        mode,
        pendulum,
        max_step: 2.0 * std::f64::consts::PI
            / pendulum.small_oscillation_frequency()
            / steps_per_libration,
        single_kick_threshold: 0.5 * pendulum.half_width(),
    }
}

#[test]
fn free_mode_survival_matches_the_series() {
    // walls at +-1 (|alpha| = 4, epsilon = 1), D = 2, t_diff = 1; kicks sigma = 0.02 = L/50.
    // The discrete walk overshoots the wall: to first order the wall moves out by
    // 0.5826 sigma (Siegmund 1979), changing S by < 0.007 here, one binomial stderr at N = 2000;
    // so the series must agree within 5 binomial stderr at every time.
    let pendulum = Pendulum::new(4.0, 1.0);
    let kicks = GaussianKicks::new(1e4, 0.02);
    let dynamics = dynamics(Mode::Free, pendulum, 64.0);
    let spec = EnsembleSpec {
        seed: 5,
        stars: 2000,
        initial: Initial::Centre,
        duration: 0.5,
        output_interval: 0.05,
    };
    let records = ensemble::run(&spec, &dynamics, &kicks, Some(2), &|| {}).unwrap();
    let series = time_series(&records, &spec.output_times());
    for p in &series {
        let predicted = 1.0 - free_diffusion_survival(kicks.diffusion(), 1.0, 0.0, p.time);
        let se = (predicted * (1.0 - predicted) / 2000.0)
            .sqrt()
            .max(1.0 / 2000.0);
        assert!(
            (p.escaped.value - predicted).abs() < 5.0 * se,
            "t = {}: escaped {} vs series {predicted}",
            p.time,
            p.escaped.value
        );
    }
    // and the measured D is the sampler's
    let last = series.last().unwrap();
    assert!(
        (last.diffusion.value - kicks.diffusion()).abs() < 5.0 * last.diffusion.stderr.unwrap()
    );
    // the late-time escaped fraction is substantial, so the test has power
    assert!(last.escaped.value > 0.5);
}

fn pendulum_run(steps_per_libration: f64) -> Vec<StarRecord> {
    // Delta = (4/pi) tau_lib / t_diff = 0.04; 12 libration periods
    let pendulum = Pendulum::new(4.0, 1.0);
    let kicks = GaussianKicks::new(1000.0, (2.0 * 0.02 / 1000.0f64).sqrt());
    let dynamics = dynamics(Mode::Pendulum, pendulum, steps_per_libration);
    let spec = EnsembleSpec {
        seed: 9,
        stars: 1000,
        initial: Initial::Island,
        duration: 12.0 * std::f64::consts::PI,
        output_interval: 3.0 * std::f64::consts::PI,
    };
    ensemble::run(&spec, &dynamics, &kicks, Some(2), &|| {}).unwrap()
}

#[test]
fn halving_the_step_changes_no_escape_measurably() {
    // The same seeds give the same kicks at the same times; only the libration phase a kick
    // meets moves (by < dt). Paired comparison (McNemar): if the step does not matter, the
    // stars that escape with one step and not the other split evenly, and
    // |n_10 - n_01| < 5 sqrt(n_10 + n_01).
    let coarse = pendulum_run(32.0);
    let fine = pendulum_run(64.0);
    let (mut n10, mut n01, mut escaped) = (0i64, 0i64, 0);
    for (a, b) in coarse.iter().zip(&fine) {
        escaped += a.last.escaped as i64;
        match (a.last.escaped, b.last.escaped) {
            (true, false) => n10 += 1,
            (false, true) => n01 += 1,
            _ => {}
        }
    }
    assert!(escaped > 100, "only {escaped} escapes: no power");
    let d = (n10 - n01).abs() as f64;
    assert!(
        d <= 5.0 * ((n10 + n01) as f64).sqrt(),
        "n10 {n10} n01 {n01}"
    );
    // escape times agree too where both escaped
    let both: Vec<f64> = coarse
        .iter()
        .zip(&fine)
        .filter(|(a, b)| a.last.escaped && b.last.escaped)
        .map(|(a, b)| a.last.escape_time.unwrap() - b.last.escape_time.unwrap())
        .collect();
    let mean = both.iter().sum::<f64>() / both.len() as f64;
    let sd = (both.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / both.len() as f64).sqrt();
    assert!(mean.abs() <= 5.0 * sd / (both.len() as f64).sqrt() + 1e-12);
}

#[test]
fn pendulum_without_kicks_conserves_energy_over_8_gyr() {
    // the fiducial pendulum, 256 steps per libration, no encounters in 8 Gyr (rate 1e-12)
    let scenario = erasure::scenario::load(None).unwrap();
    let res = scenario.resonance().unwrap();
    let pendulum = res.pendulum();
    let kicks = GaussianKicks::new(1e-12, 0.0);
    let dynamics = dynamics(Mode::Pendulum, pendulum, 256.0);
    for amplitude in [0.1, 0.5, 0.9] {
        let mut star = StarState::new(3, 0, Initial::Orbit { amplitude }, &dynamics, &kicks);
        let h0 = star.energy(&dynamics);
        let mut worst: f64 = 0.0;
        for k in 1..=80 {
            star.advance_to(units::from_gyr(0.1 * k as f64), &dynamics, &kicks);
            worst = worst.max((star.energy(&dynamics) - h0).abs());
        }
        assert_eq!(star.encounters, 0);
        assert!(
            worst < 1e-6 * pendulum.epsilon,
            "amplitude {amplitude}: {worst}"
        );
    }
}

fn real_run(seed: u64, threads: usize) -> Vec<StarRecord> {
    let scenario = erasure::scenario::load(None).unwrap();
    let res = scenario.resonance().unwrap();
    let mut pop = scenario.population();
    pop.mass_function.mass_min = 1e7; // ~30 encounters per Myr: fast
    let sampler = ExactSampler::new(&res, &pop, KickFrame::GalacticCentre);
    let dynamics = dynamics(Mode::Pendulum, res.pendulum(), 64.0);
    let spec = EnsembleSpec {
        seed,
        stars: 12,
        initial: Initial::Island,
        duration: units::from_gyr(0.3),
        output_interval: units::from_gyr(0.1),
    };
    ensemble::run(&spec, &dynamics, &sampler, Some(threads), &|| {}).unwrap()
}

fn bits(records: &[StarRecord]) -> String {
    // JSON of f64 is the shortest round-tripping form: equal strings <=> equal bits (NaN -> null)
    serde_json::to_string(records).unwrap()
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    assert_eq!(bits(&real_run(77, 1)), bits(&real_run(77, 2)));
}

#[test]
fn same_seed_repeats_and_a_different_seed_differs() {
    let a = real_run(78, 2);
    assert_eq!(bits(&a), bits(&real_run(78, 2)));
    let c = real_run(79, 2);
    assert_ne!(bits(&a), bits(&c));
    // not only the bits: the kick sums of every star differ
    assert!(
        a.iter()
            .zip(&c)
            .all(|(x, y)| x.last.kick_sum != y.last.kick_sum)
    );
}

#[test]
fn checkpoint_restart_is_bit_identical() {
    let scenario = erasure::scenario::load(None).unwrap();
    let res = scenario.resonance().unwrap();
    let mut pop = scenario.population();
    pop.mass_function.mass_min = 1e7;
    let sampler = ExactSampler::new(&res, &pop, KickFrame::FixedCentre);
    let dynamics = dynamics(Mode::Pendulum, res.pendulum(), 64.0);
    let (t1, t2) = (units::from_gyr(0.13), units::from_gyr(0.4));
    let mut continuous = StarState::new(4, 2, Initial::Island, &dynamics, &sampler);
    continuous.advance_to(t1, &dynamics, &sampler);
    let saved = serde_json::to_string(&continuous).unwrap();
    continuous.advance_to(t2, &dynamics, &sampler);
    let mut restarted: StarState = serde_json::from_str(&saved).unwrap();
    restarted.advance_to(t2, &dynamics, &sampler);
    assert!(continuous.encounters > 1000);
    assert_eq!(
        serde_json::to_string(&continuous).unwrap(),
        serde_json::to_string(&restarted).unwrap()
    );
}

#[test]
fn a_star_range_run_alone_matches_the_whole_run() {
    let scenario = erasure::scenario::load(None).unwrap();
    let res = scenario.resonance().unwrap();
    let mut pop = scenario.population();
    pop.mass_function.mass_min = 1e8;
    let sampler = ExactSampler::new(&res, &pop, KickFrame::FixedCentre);
    let dynamics = dynamics(Mode::Pendulum, res.pendulum(), 64.0);
    let spec = EnsembleSpec {
        seed: 1,
        stars: 10,
        initial: Initial::Centre,
        duration: units::from_gyr(0.2),
        output_interval: units::from_gyr(0.1),
    };
    let whole = ensemble::run(&spec, &dynamics, &sampler, Some(2), &|| {}).unwrap();
    let mut parts = ensemble::run_range(&spec, &dynamics, &sampler, 0..4, Some(1), &|| {}).unwrap();
    parts.extend(ensemble::run_range(&spec, &dynamics, &sampler, 4..10, Some(2), &|| {}).unwrap());
    assert_eq!(bits(&whole), bits(&parts));
}

#[test]
fn libration_fokker_planck_matches_the_pendulum_in_the_slow_diffusion_limit() {
    // Delta = (4/pi) tau_lib / t_diff = 0.04 (25 librations per t_diff), Gaussian kicks of
    // Delta I_half/100: the J Fokker-Planck escaped fraction must match the Monte Carlo within
    // 5 binomial stderr (1500 stars: stderr <= 0.013) at t/t_diff = 1/8 .. 1/2, from the
    // centre and from a uniform island. (The validation run shows the O(Delta) and O(kick)
    // systematics are below one stderr here.) The free series differs by up to 0.22.
    use erasure::montecarlo::prediction::{InitialAction, libration_escaped_fraction};
    let pendulum = Pendulum::new(4.0, 1.0);
    let tau = std::f64::consts::PI;
    let t_diff = 4.0 / std::f64::consts::PI * tau / 0.04;
    let d = 4.0 / (2.0 * t_diff);
    let sigma = 0.01;
    let kicks = GaussianKicks::with_diffusion(d, sigma);
    let dynamics = dynamics(Mode::Pendulum, pendulum, 64.0);
    for (initial, action) in [
        (Initial::Centre, InitialAction::Centre),
        (Initial::Island, InitialAction::Uniform),
    ] {
        let spec = EnsembleSpec {
            seed: 12,
            stars: 1500,
            initial,
            duration: 0.5 * t_diff,
            output_interval: 0.125 * t_diff,
        };
        let records = ensemble::run(&spec, &dynamics, &kicks, Some(2), &|| {}).unwrap();
        let times = spec.output_times();
        let series = time_series(&records, &times);
        let (predicted, err) = libration_escaped_fraction(&pendulum, d, action, &times);
        assert!(err < 2e-3);
        for (p, q) in series.iter().zip(&predicted) {
            let se = (q * (1.0 - q) / 1500.0).sqrt().max(1.0 / 1500.0);
            assert!(
                (p.escaped.value - q).abs() < 5.0 * se,
                "{initial:?} t = {}: MC {} vs J-FP {q}",
                p.time / t_diff,
                p.escaped.value
            );
        }
    }
}

/// Time-major epochs (with a stop half-way through one epoch, and the state sent through
/// serde as a checkpoint would) give the star-major accumulator and rows bit for bit; and a
/// control: the same run with one star's stream state changed mid-run must differ.
#[test]
fn epochs_equal_the_star_major_run_bit_for_bit() {
    let scenario = erasure::scenario::load(None)
        .unwrap()
        .with_overrides(&[
            ("ensemble.stars".into(), toml::Value::Integer(24)),
            ("ensemble.duration_gyr".into(), toml::Value::Float(0.5)),
            (
                "ensemble.output_interval_myr".into(),
                toml::Value::Float(100.0),
            ),
        ])
        .unwrap();
    let setup = erasure::report::run::setup(&scenario).unwrap();
    let predictions = Predictions::new(&setup);
    let sampler = setup.sampler();
    let dynamics = setup.dynamics();
    let free = Some(predictions.free_series());
    let (star_major, rows) = ensemble::accumulate_range(
        &setup.spec,
        &dynamics,
        &sampler,
        free,
        0..setup.spec.stars,
        Some(2),
        true,
        &|| {},
    )
    .unwrap();

    let mut state = RunState::new(&setup.spec, &dynamics, &sampler, free);
    let ends = epoch_ends(&state.records.times, units::from_gyr(0.2));
    assert_eq!(ends, vec![2, 4, 5]);
    // the first epoch stopped after 10 stars, then the state is "saved" and "read"
    let done = std::sync::atomic::AtomicU64::new(0);
    let stop = || done.load(std::sync::atomic::Ordering::SeqCst) >= 10;
    let count = |_| {
        done.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| assert!(!state.advance(ends[0], &dynamics, &sampler, &stop, &count)));
    assert_eq!(state.reached(), 0);
    let json = serde_json::to_string(&state.flights).unwrap();
    let records = serde_json::to_string(&state.records).unwrap();
    let mut state = RunState {
        flights: serde_json::from_str(&json).unwrap(),
        records: serde_json::from_str(&records).unwrap(),
    };
    state
        .validate(&setup.spec, &state.records.mass_bin_edges.clone(), free)
        .unwrap();
    let mut control = state.clone();
    for &end in &ends {
        assert!(state.advance(end, &dynamics, &sampler, &|| false, &|_| {}));
        state
            .validate(&setup.spec, &state.records.mass_bin_edges.clone(), free)
            .unwrap();
    }
    let (time_major, time_rows) = state.finish(true);
    assert_eq!(time_major, star_major);
    assert_eq!(
        serde_json::to_string(&time_major).unwrap(),
        serde_json::to_string(&star_major).unwrap()
    );
    assert_eq!(time_rows, rows);

    // the closed accumulator is valid for its run; forged ones are refused, not merged
    let edges = star_major.mass_bin_edges.clone();
    let times = setup.spec.output_times();
    star_major.validate(&times, &edges, free).unwrap();
    let mut forged = star_major.clone();
    forged.per_time.pop();
    assert!(forged.validate(&times, &edges, free).is_err());
    let mut forged = star_major.clone();
    forged.per_time[1].escaped = setup.spec.stars + 1;
    assert!(forged.validate(&times, &edges, free).is_err());
    let mut forged = star_major.clone();
    forged.escaped_by_largest_kick_bin.push(0);
    assert!(forged.validate(&times, &edges, free).is_err());
    let mut forged = star_major.clone();
    forged.stars = 0..setup.spec.stars + 1;
    assert!(forged.validate(&times, &edges, free).is_err());
    assert!(star_major.validate(&times[1..], &edges, free).is_err());

    // control: star 3's stream moved on by one draw must change the result
    let _: u64 = rand::Rng::next_u64(&mut control.flights[3].state.rng);
    for &end in &ends {
        control.advance(end, &dynamics, &sampler, &|| false, &|_| {});
    }
    assert_ne!(control.finish(false).0, star_major);
}
