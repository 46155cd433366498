//! The hybrid sampler against the exact one: two code paths that must agree.
//!
//! 1. The split: no weak encounter exceeds the kick limit L (brute force over random geometries,
//!    with a control that a boundary 20% too small is caught), b*(M, u) is monotone, the weak
//!    kicks have zero mean, and the strong and weak parts of D add up to the analytic D.
//! 2. The strong sampler: its (M, u, b, Delta I) against the exact sampler's draws restricted to
//!    b <= b*(M, u) (two-sample KS), and its rate against the exact strong fraction.
//! 3. Whole ensembles: exact and hybrid runs of the same scenario give the same escaped and
//!    untrapped fractions, tail probabilities P(|X| > c) of the kick sum X, D_measured and
//!    Delta I_rms (all within k = 5 combined standard errors) and the same distribution of X
//!    (two-sample KS at p > 1e-6), over several seeds, three weak-kick limits, free and pendulum
//!    modes, fixed-centre and tidal kicks; and a deliberately bad setting (a limit of 1e3
//!    Delta I_half, which turns the whole heavy-tailed process into one Gaussian) is rejected by
//!    the same comparison, so the test can fail.
//! 4. The calibrated response (`[subhaloes] response = "calibrated"`, fixed-centre kicks): the
//!    calibrated weak set is bounded by L (with controls), b* stays monotone, the calibrated
//!    D_weak matches a Monte Carlo of the calibrated weak encounters, the strong sampler draws
//!    the calibrated exact sampler's strong encounters, and whole ensembles agree as in 3 (two
//!    limits and the bad setting in each mode; the impulse's hybrid against the calibrated
//!    exact run is rejected too).
//!
//! The reduced ensemble scenario: the fiducial resonance (the corotation bar, Delta I_half = 151
//! kpc km/s, tau_lib = 0.88 Gyr) and population restricted to M in [1e9, 1e10] M_sun (88% of the
//! fiducial D_II and all of its single-kick escapes) with the density x 20, run for 1 Gyr, so that
//! D t / Delta I_half^2 = 0.4 (escapes are common: ~0.3 of the stars in free mode) while a star
//! meets only ~9e3 encounters (the exact side affordable). It exercises every code path of the
//! hybrid: the cell table and thinning, the weak Gaussian per decade and per stretch between
//! kicks, the Brownian-bridge crossing, the stepped free mode, both kick models. The lower decades,
//! left out here, only add weak variance, whose value is checked by quadrature in test 1 (and
//! they are in the strong-sampler tests).

mod calibrated;
mod ensembles;
mod split;
mod strong;

use erasure::diffusion::calibrated::calibrated_diffusion_coefficient;
use erasure::montecarlo::encounter::{EncounterSampler, ExactSampler};
use erasure::montecarlo::hybrid::{HybridSampler, RunSampler, WeakBoundary};
use erasure::montecarlo::star::{Initial, Mode, StarDynamics, StarState, single_kick_threshold};
use erasure::montecarlo::{ensemble, ensemble::EnsembleSpec};
use erasure::resonance::Resonance;
use erasure::rng::star_stream;
use erasure::subhalo::KickFrame;
use erasure::subhalo::response::ResponseTable;
use erasure::subhalo::{SubhaloPopulation, SubhaloProfile};
use erasure::{diffusion, scenario};
use rand::RngExt;
use rayon::prelude::*;
use std::sync::OnceLock;

const K_SIGMA: f64 = 5.0;
const P_MIN: f64 = 1e-6;
/// Stars per ensemble run (exact and hybrid alike): with escaped fractions p ~ 0.1-0.4 the
/// two-proportion standard error is sqrt(2 p (1 - p) / 5000) = 0.006-0.010, so k = 5 resolves
/// differences of 0.03-0.05; the bad setting differs by more (measured: z = 6-8 with fixed-centre
/// kicks; the tidal control runs with 4 x STARS, see `hybrid_equals_exact_tidal_free`).
const STARS: u64 = 5000;

fn fiducial() -> (Resonance, SubhaloPopulation) {
    let s = scenario::load(None).expect("the embedded fiducial scenario");
    (s.resonance().expect("a resonance"), s.population())
}

/// The fiducial population's hybrid sampler of `kick` at L = 0.05 Delta I_half and the pendulum
/// step tau_lib/256, built once for the tests that read it (four for the fixed centre, three
/// for tidal kicks, whose weak quadrature is the slow part of building one).
fn fiducial_hybrid(kick: KickFrame) -> &'static HybridSampler {
    static FIXED_CENTRE: OnceLock<HybridSampler> = OnceLock::new();
    static TIDAL: OnceLock<HybridSampler> = OnceLock::new();
    let cell = match kick {
        KickFrame::FixedCentre => &FIXED_CENTRE,
        KickFrame::GalacticCentre => &TIDAL,
    };
    cell.get_or_init(|| {
        let (res, pop) = fiducial();
        HybridSampler::new(&res, &pop, kick, 0.05, res.libration_period() / 256.0)
    })
}

/// The reduced ensemble scenario of `kick` (module docs): the fiducial resonance with a bar
/// weaker by `bar_factor` in epsilon, the population restricted to [1e8, 1e10] M_sun, and the
/// run's duration (internal time).
fn reduced(kick: KickFrame) -> (Resonance, SubhaloPopulation, f64) {
    let (mut res, mut pop) = fiducial();
    let (bar_factor, duration_gyr) = match kick {
        KickFrame::FixedCentre => (25.0, 1.0),
        KickFrame::GalacticCentre => (100.0, 2.0),
    };
    res.epsilon /= bar_factor;
    pop.mass_function.mass_min = 1e8;
    (res, pop, erasure::units::from_gyr(duration_gyr))
}

fn dynamics(res: &Resonance, mode: Mode) -> StarDynamics {
    StarDynamics {
        mode,
        pendulum: res.pendulum(),
        max_step: res.libration_period() / 256.0,
        single_kick_threshold: single_kick_threshold(res.half_width()),
    }
}

/// Asymptotic Kolmogorov p-value of the two-sample KS statistic d (sizes n, m), with Stephens'
/// correction on the effective size n m / (n + m).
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
