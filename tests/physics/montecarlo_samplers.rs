//! Distribution tests of the exact encounter samplers: Kolmogorov-Smirnov against exact CDFs.
//!
//! Each test draws N = 200 000 values from a fixed-seed stream and requires the KS p-value to be
//! above 1e-6. At that level the KS statistic must stay below lambda_c / sqrt(N) with
//! lambda_c = sqrt(ln(2/1e-6)/2) = 2.69, so each test detects any deviation of the sampled CDF
//! from the exact one larger than sup |Delta F| = 2.69 / sqrt(2e5) = 0.0060 (stated per test).
//! With a correct sampler the test fails for one seed in a million.

use erasure::math::geometry::unit_disc_point;
use erasure::rng::star_stream;
use erasure::subhalo::MassFunction;
use erasure::subhalo::samplers::{FluxSpeedSampler, MassSampler, fold_power_law};
use erasure::subhalo::velocity::{
    fisher_cosine, fisher_gap, fold_by_two, relative_velocity_direction,
};
use rand_distr::{Distribution, Exp1};
use statrs::function::erf::erf;
use std::f64::consts::{PI, SQRT_2};

const N: usize = 200_000;
const P_MIN: f64 = 1e-6;

/// The asymptotic Kolmogorov p-value of the KS statistic `d` for `n` samples, with Stephens'
/// (1970) finite-n correction lambda = (sqrt n + 0.12 + 0.11/sqrt n) d.
fn ks_p_value(d: f64, n: usize) -> f64 {
    let sn = (n as f64).sqrt();
    let lambda = (sn + 0.12 + 0.11 / sn) * d;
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

/// KS statistic of `sample` against `cdf`.
fn ks_statistic(mut sample: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    sample.sort_by(f64::total_cmp);
    let n = sample.len() as f64;
    sample
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let f = cdf(x);
            (f - i as f64 / n).abs().max(((i + 1) as f64 / n - f).abs())
        })
        .fold(0.0, f64::max)
}

fn assert_ks(name: &str, sample: Vec<f64>, cdf: impl Fn(f64) -> f64) {
    let n = sample.len();
    let d = ks_statistic(sample, cdf);
    let p = ks_p_value(d, n);
    assert!(p > P_MIN, "{name}: KS D = {d:.5}, p = {p:.2e} for N = {n}");
}

fn mass_function(half_mode_mass: Option<f64>) -> MassFunction {
    MassFunction {
        amplitude: 3.26e-5,
        pivot: 2.52e7,
        slope: 1.9,
        half_mode_mass,
        suppression_exponent: 1.3,
        mass_min: 1e5,
        mass_max: 1e10,
    }
}

/// integral of M^(-alpha) S(M) dM from lo to m, composite Gauss-Legendre in ln M (40 panels of
/// 20 nodes per decade: the integrand is smooth in ln M, so this is exact to ~1e-14).
fn mass_integral(mf: &MassFunction, lo: f64, m: f64) -> f64 {
    let gl = gauss_quad::GaussLegendre::new(20.try_into().unwrap());
    let (a, b) = (lo.ln(), m.ln());
    let panels = ((b - a) / std::f64::consts::LN_10 * 40.0).ceil().max(1.0) as usize;
    let h = (b - a) / panels as f64;
    (0..panels)
        .map(|k| {
            let (pa, pb) = (a + k as f64 * h, a + (k + 1) as f64 * h);
            gl.integrate(pa, pb, |t| {
                let mass = t.exp();
                let s = mf.half_mode_mass.map_or(1.0, |m_hm| {
                    (1.0 + m_hm / mass).powf(-mf.suppression_exponent)
                });
                mass.powf(-mf.slope) * s * mass
            })
        })
        .sum()
}

#[test]
fn cdm_mass_sampler_follows_the_power_law() {
    // exact CDF (M^(1-a) - lo^(1-a)) / (hi^(1-a) - lo^(1-a)); detects sup |dF| > 0.006
    // for both draws of the law: inversion (the hybrid's) and folding (the exact sampler's)
    let mf = mass_function(None);
    let sampler = MassSampler::new(&mf);
    for folded in [false, true] {
        let mut rng = star_stream(11, 0);
        let sample: Vec<f64> = (0..N)
            .map(|_| {
                if folded {
                    sampler.sample_by_exponential(&mut rng).ln()
                } else {
                    sampler.sample(&mut rng).ln()
                }
            })
            .collect();
        let q = 1.0 - mf.slope;
        let (lo, hi) = (mf.mass_min.powf(q), mf.mass_max.powf(q));
        assert_ks(&format!("CDM mass (ln M), folded {folded}"), sample, |t| {
            ((t.exp()).powf(q) - lo) / (hi - lo)
        });
    }
}

#[test]
fn wdm_mass_sampler_follows_the_suppressed_power_law() {
    // m_WDM = 3 keV: M_hm = 1e10/0.7 * 3^(-10/3) = 3.66e8 M_sun, inside the mass range, so both
    // pieces of the envelope and the rejection step are exercised. Detects sup |dF| > 0.006.
    for m_hm in [1e10 / 0.7 * 3f64.powf(-10.0 / 3.0), 3e4, 5e10] {
        let mf = mass_function(Some(m_hm));
        let sampler = MassSampler::new(&mf);
        // CDF on a log grid, linearly interpolated in ln M (grid spacing 1/400 decade: the
        // interpolation error is < 1e-6, far below the KS resolution)
        let grid: Vec<f64> = (0..=2000)
            .map(|i| 1e5 * 10f64.powf(i as f64 / 400.0))
            .collect();
        let mut cum = vec![0.0];
        for w in grid.windows(2) {
            let last = *cum.last().unwrap();
            cum.push(last + mass_integral(&mf, w[0], w[1]));
        }
        let total = *cum.last().unwrap();
        let cdf = |m: f64| {
            let pos = (m / 1e5).log10() * 400.0;
            let i = (pos.floor() as usize).min(1999);
            let f = pos - i as f64;
            (cum[i] + f * (cum[i + 1] - cum[i])) / total
        };
        // both draws of the law: inversion (the hybrid's) and folding (the exact sampler's)
        for folded in [false, true] {
            let mut rng = star_stream(12, 0);
            let sample: Vec<f64> = (0..N)
                .map(|_| {
                    if folded {
                        sampler.sample_by_exponential(&mut rng)
                    } else {
                        sampler.sample(&mut rng)
                    }
                })
                .collect();
            assert_ks(
                &format!("WDM mass, M_hm = {m_hm:.2e}, folded {folded}"),
                sample,
                cdf,
            );
        }
    }
}

/// The exact CDF of the flux-weighted speed law u f(u)/<u>, from
/// int_{-inf}^Y y^2 phi((y - v)/s) dy = s [(v^2 + s^2) Phi(z) - (2 v s + s^2 z) phi(z)], z = (Y - v)/s
/// (substitute y = v + s z, int z phi = -phi, int z^2 phi = Phi - z phi).
fn flux_speed_cdf(v: f64, s: f64) -> impl Fn(f64) -> f64 {
    let big_phi = |z: f64| 0.5 * (1.0 + erf(z / SQRT_2));
    let phi = |z: f64| (-0.5 * z * z).exp() / (2.0 * PI).sqrt();
    let h = move |y: f64, v: f64| {
        let z = (y - v) / s;
        s * ((v * v + s * s) * big_phi(z) - (2.0 * v * s + s * s * z) * phi(z))
    };
    let g = move |u: f64| (h(u, v) - h(0.0, v)) - (h(u, -v) - h(0.0, -v));
    let total = g(v + 40.0 * s);
    move |u| g(u) / total
}

#[test]
fn flux_weighted_speed_sampler_follows_u_f_of_u() {
    // fiducial (v_* = 230, sigma = 200) and two extreme ratios; detects sup |dF| > 0.006
    for (v, s) in [(230.0, 200.0), (20.0, 200.0), (600.0, 100.0)] {
        let sampler = FluxSpeedSampler::new(v, s);
        let mut rng = star_stream(13, 0);
        let sample: Vec<f64> = (0..N).map(|_| sampler.sample(&mut rng)).collect();
        assert_ks(&format!("speed v={v} s={s}"), sample, flux_speed_cdf(v, s));
    }
}

#[test]
fn flux_speed_cdf_matches_quadrature_of_the_density() {
    // guards the closed-form CDF used above: d/du of it must be prop. to u^2 [..] (central diff)
    let (v, s) = (230.0, 200.0);
    let cdf = flux_speed_cdf(v, s);
    let dens = |u: f64| {
        u * u
            * ((-(u - v) * (u - v) / (2.0 * s * s)).exp()
                - (-(u + v) * (u + v) / (2.0 * s * s)).exp())
    };
    let r1 = (cdf(300.0 + 1e-3) - cdf(300.0 - 1e-3)) / 2e-3 / dens(300.0);
    let r2 = (cdf(50.0 + 1e-3) - cdf(50.0 - 1e-3)) / 2e-3 / dens(50.0);
    assert!((r1 / r2 - 1.0).abs() < 1e-6);
}

#[test]
fn fisher_cosine_follows_von_mises_fisher() {
    // CDF (e^(xi mu) - e^(-xi)) / (e^xi - e^(-xi)) = expm1(xi (mu + 1)) / expm1(2 xi);
    // xi from the slow (u -> 0) to the fast tail; detects sup |dF| > 0.006
    for xi in [1e-3, 0.5, 1.7, 8.0, 40.0] {
        let mut rng = star_stream(14, 0);
        let sample: Vec<f64> = (0..N).map(|_| fisher_cosine(&mut rng, xi)).collect();
        assert_ks(&format!("Fisher xi={xi}"), sample, |mu| {
            (xi * (mu + 1.0)).exp_m1() / (2.0 * xi).exp_m1()
        });
    }
}

/// The Fisher CDF in mu, (e^(xi mu) - e^(-xi)) / (e^xi - e^(-xi)).
fn fisher_cdf(xi: f64) -> impl Fn(f64) -> f64 {
    move |mu| (xi * (mu + 1.0)).exp_m1() / (2.0 * xi).exp_m1()
}

#[test]
fn fisher_gap_follows_von_mises_fisher() {
    // mu = 1 - y from the folded exponential (the exact sampler's draw), at concentrations on
    // both sides of the fold's threshold 1e-3 (1e-4 takes the inversion); KS detects
    // sup |dF| > 0.006. Moments: the mean cosine is the Langevin function L(xi) and
    // Var(mu) = 1 - 2 L/xi - L^2; with N = 2e5 the sample mean must lie within
    // 6 sqrt(Var/N) of L (fails for a correct sampler with probability 2e-9).
    for xi in [1e-4, 1e-3, 0.05, 0.5, 1.7, 8.0, 40.0] {
        let mut rng = star_stream(19, 0);
        let sample: Vec<f64> = (0..N).map(|_| 1.0 - fisher_gap(&mut rng, xi)).collect();
        let l = erasure::subhalo::velocity::langevin(xi);
        let var = 1.0 - 2.0 * l / xi - l * l;
        let mean = sample.iter().sum::<f64>() / N as f64;
        assert!(
            (mean - l).abs() < 6.0 * (var / N as f64).sqrt(),
            "xi = {xi}: mean cosine {mean} against L = {l}"
        );
        assert!(sample.iter().all(|mu| (-1.0..=1.0).contains(mu)));
        assert_ks(&format!("Fisher gap xi={xi}"), sample, fisher_cdf(xi));
    }
}

#[test]
fn truncating_instead_of_folding_the_exponential_is_rejected() {
    // control for the test above: y = min(E/xi, 2) has the right density below 2 but an atom
    // of e^(-2 xi) = 0.033 at y = 2 (xi = 1.7), five times the KS resolution 0.006
    let xi = 1.7;
    let mut rng = star_stream(20, 0);
    let sample: Vec<f64> = (0..N)
        .map(|_| {
            let e: f64 = Exp1.sample(&mut rng);
            1.0 - (e / xi).min(2.0)
        })
        .collect();
    let d = ks_statistic(sample, fisher_cdf(xi));
    assert!(ks_p_value(d, N) < 1e-6, "D = {d}");
}

#[test]
fn fisher_gap_fold_is_exact_after_the_product() {
    // fold_by_two(t) must equal t mod 2 exactly (Rust's % on f64 is fmod, exact) for every t the
    // sampler can form, t = E/xi <= 45/1e-3: a dense grid of 2e6 values spread geometrically over
    // [1e-300, 4.5e4] plus the neighbours of even integers (where a floor off by one would show
    // as y = 2 or y < 0), and +inf -> 2. Exactness is what the proof in `fisher_gap` claims, so
    // any mismatch fails; the grid covers every binade of the domain with ~4e4 values each.
    let mut checked = 0;
    let mut check = |t: f64| {
        let y = fold_by_two(t);
        assert_eq!(
            y.to_bits(),
            (t % 2.0).to_bits(),
            "t = {t:e}: {y} vs {}",
            t % 2.0
        );
        checked += 1;
    };
    let (lo, hi): (f64, f64) = (1e-300, 4.5e4);
    let n = 2_000_000;
    for i in 0..=n {
        check(lo * (hi / lo).powf(i as f64 / n as f64));
    }
    for k in 0..22_500u32 {
        let even = 2.0 * k as f64;
        for t in [even, even.next_up(), even.next_down()] {
            if t >= 0.0 {
                check(t);
            }
        }
    }
    assert!(checked > 2_000_000);
    assert_eq!(fold_by_two(f64::INFINITY), 2.0);
}

#[test]
fn mass_fold_agrees_with_the_exact_remainder() {
    // The folded mass M = lo e^z (q < 0) or hi e^-z (q > 0), z = t mod W with t = E/|q|, must
    // agree with the same formula evaluated with the exact remainder fmod(t, W) (Rust's %) to
    // the bound proved in `MassSampler::sample_by_exponential`: |z - fmod| <= 2^-52 t, so
    // |ln(M / M_ref)| <= 2^-52 t + 4 ulp (the two exponentials' and the products' rounding).
    // Grid: 1e6 values of E over [0, 45] (every E the ziggurat returns but with probability
    // 3e-20) and the neighbours of every multiple of W, where an off-by-one K shows, for the CDM
    // slope (q = -0.9) and the WDM envelope below M_hm (q = +0.4).
    let (lo, hi): (f64, f64) = (1e5, 1e10);
    for p in [1.9, 0.6] {
        let q: f64 = 1.0 - p;
        let w = (hi / lo).ln();
        let reference = |e: f64| {
            let t = e * (1.0 / q.abs());
            let z = t % w;
            if q < 0.0 {
                lo * z.exp()
            } else {
                hi * (-z).exp()
            }
        };
        let check = |e: f64| {
            let m = fold_power_law(lo, hi, p, e);
            assert!((lo..=hi).contains(&m), "p = {p}, E = {e}: M = {m}");
            let t = e / q.abs();
            let m_ref = reference(e);
            let err = (m / m_ref).ln().abs();
            // the wrap at an integer K: fmod gives ~W where the fold may give ~0 (or the
            // reverse); both ends are the same point of the folded exponential's circle, and the
            // clamp keeps M in range: accept either end there
            let near_end = (m_ref / lo).ln() < 1e-12 * w || (hi / m_ref).ln() < 1e-12 * w;
            assert!(
                err <= 2f64.powi(-52) * t + 1e-15 || near_end,
                "p = {p}, E = {e:e}: M = {m:e} vs {m_ref:e} ({err:e})"
            );
        };
        for i in 0..=1_000_000 {
            check(45.0 * i as f64 / 1e6);
        }
        let mut k = 1.0;
        while k * w * q.abs() < 45.0 {
            let e = k * w * q.abs();
            for x in [e, e.next_up(), e.next_down()] {
                check(x);
            }
            k += 1.0;
        }
    }
}

#[test]
fn direction_has_fisher_cosine_about_minus_e_phi_and_uniform_azimuth() {
    let xi = 1.7;
    let mut rng = star_stream(15, 0);
    let dirs: Vec<_> = (0..N)
        .map(|_| relative_velocity_direction(&mut rng, xi))
        .collect();
    for d in &dirs {
        assert!((d.norm() - 1.0).abs() < 1e-12);
    }
    assert_ks("direction mu", dirs.iter().map(|d| -d.y).collect(), |mu| {
        (xi * (mu + 1.0)).exp_m1() / (2.0 * xi).exp_m1()
    });
    // azimuth atan2(z, x) uniform on (-pi, pi]; detects sup |dF| > 0.006
    assert_ks(
        "direction azimuth",
        dirs.iter().map(|d| d.z.atan2(d.x)).collect(),
        |a| (a + PI) / (2.0 * PI),
    );
}

#[test]
fn impact_point_is_uniform_on_the_disc() {
    // radius CDF rho^2 and angle uniform; detects sup |dF| > 0.006 in either
    let mut rng = star_stream(16, 0);
    let pts: Vec<_> = (0..N).map(|_| unit_disc_point(&mut rng)).collect();
    assert_ks(
        "disc radius",
        pts.iter().map(|p| p.2.sqrt()).collect(),
        |r| r * r,
    );
    assert_ks(
        "disc angle",
        pts.iter().map(|p| p.1.atan2(p.0)).collect(),
        |a| (a + PI) / (2.0 * PI),
    );
}

#[test]
fn ks_test_rejects_a_wrong_law() {
    // the test's own power: a flux-weighted sample tested against the unweighted f(u) law fails
    let (v, s) = (230.0, 200.0);
    let sampler = FluxSpeedSampler::new(v, s);
    let mut rng = star_stream(17, 0);
    let sample: Vec<f64> = (0..N).map(|_| sampler.sample(&mut rng)).collect();
    // unweighted f(u) CDF: numerical, from the density by the trapezoid rule on a fine grid
    let du = 0.05;
    let f = |u: f64| {
        u / v
            * ((-(u - v) * (u - v) / (2.0 * s * s)).exp()
                - (-(u + v) * (u + v) / (2.0 * s * s)).exp())
    };
    let grid: Vec<f64> = (0..=60_000).map(|i| i as f64 * du).collect();
    let mut cum = vec![0.0];
    for w in grid.windows(2) {
        let last = *cum.last().unwrap();
        cum.push(last + 0.5 * du * (f(w[0]) + f(w[1])));
    }
    let total = *cum.last().unwrap();
    let cdf = |u: f64| {
        let i = ((u / du) as usize).min(59_999);
        cum[i] / total
    };
    let d = ks_statistic(sample, cdf);
    assert!(ks_p_value(d, N) < 1e-6, "D = {d}");
}

#[test]
fn fixed_centre_kicks_equal_the_full_geometry_in_law() {
    // The sampler's fixed-centre path draws only mu (not the azimuth of u) and projects e_phi
    // onto the encounter plane analytically; the full 3-D construction (direction, orthonormal
    // basis, impact vector, b_vec . e_phi) must give the same law of Delta I. Two-sample KS on
    // Delta I / (kick scale M / u): with N = M = 2e5 it detects |dF| > 2.69 sqrt(2/N) = 0.0085.
    use erasure::math::geometry::perpendicular_basis;
    use erasure::montecarlo::encounter::{EncounterSampler, ExactSampler};
    use erasure::subhalo::KickFrame;
    let scenario = erasure::scenario::load(None).unwrap();
    let res = scenario.resonance().unwrap();
    let pop = scenario.population();
    let sampler = ExactSampler::new(&res, &pop, KickFrame::FixedCentre);
    let mut rng = star_stream(18, 0);
    let scale = res.radius / res.order.n_phi as f64 * 2.0 * erasure::units::G;
    let reduced: Vec<f64> = (0..N)
        .map(|_| {
            let e = sampler.sample(&mut rng);
            e.delta_i / (scale * e.mass / e.speed)
        })
        .collect();
    let speed = FluxSpeedSampler::new(pop.velocities.star_speed, pop.velocities.sigma);
    let mass = MassSampler::new(&pop.mass_function);
    let xi_per_u = pop.velocities.star_speed / pop.velocities.sigma.powi(2);
    let b_max = pop.max_impact_parameter;
    let full: Vec<f64> = (0..N)
        .map(|_| {
            let m = mass.sample(&mut rng);
            let u = speed.sample(&mut rng);
            let u_hat = relative_velocity_direction(&mut rng, u * xi_per_u);
            let (e1, e2) = perpendicular_basis(&u_hat);
            let (px, py, _) = unit_disc_point(&mut rng);
            let b_vec = (e1 * px + e2 * py) * b_max;
            let b = b_vec.norm();
            pop.profile.impulse_shape(b, pop.profile.scale_radius(m)) * b_vec.y / b
        })
        .collect();
    let mut a = reduced;
    let mut b = full;
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    // two-sample KS statistic by merging
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        if a[i] <= b[j] {
            i += 1;
        } else {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    let p = ks_p_value(d, N / 2);
    assert!(p > P_MIN, "two-sample KS D = {d}, p = {p:e}");
}

/// The two-sample KS statistic of `a` and `b` (sorted here).
fn two_sample_ks(mut a: Vec<f64>, mut b: Vec<f64>) -> f64 {
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        if a[i] <= b[j] {
            i += 1;
        } else {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

#[test]
fn exact_sample_and_the_hybrids_kick_path_give_the_same_kick_law() {
    // `ExactSampler::sample` (folded mass and Fisher draws, exponential sums for the speed, the
    // closed-form Plummer shape) against the hybrid's path (mass by inversion, the same speed
    // law, `kick_on_disc` with the Fisher inversion) on the full disc b_max: the same law of the
    // reduced kick Delta I / (K M/u), of ln M and of |b|, for both kick models and both profiles
    // (Hernquist takes the generic shape). Two-sample KS with N = M = 2e5: detects
    // |dF| > 2.69 sqrt(2/N) = 0.0085; the Kolmogorov p-value of n_eff = N/2 > 1e-6.
    use erasure::montecarlo::encounter::{EncounterSampler, ExactSampler};
    use erasure::subhalo::KickFrame;
    let fiducial = erasure::scenario::load(None).unwrap();
    let hernquist = fiducial
        .with_override("subhaloes.profile", toml::Value::String("hernquist".into()))
        .unwrap();
    for (name, scenario) in [("plummer", &fiducial), ("hernquist", &hernquist)] {
        let res = scenario.resonance().unwrap();
        let pop = scenario.population();
        let scale = res.radius / res.order.n_phi as f64 * 2.0 * erasure::units::G;
        let speed = FluxSpeedSampler::new(pop.velocities.star_speed, pop.velocities.sigma);
        let mass = MassSampler::new(&pop.mass_function);
        for kick in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
            let sampler = ExactSampler::new(&res, &pop, kick);
            let mut rng = star_stream(21, 0);
            let fast: Vec<_> = (0..N).map(|_| sampler.sample(&mut rng)).collect();
            let mut rng = star_stream(22, 0);
            let slow: Vec<_> = (0..N)
                .map(|_| {
                    let m = mass.sample(&mut rng);
                    let u = speed.sample(&mut rng);
                    sampler.kick_on_disc(&mut rng, m, u, pop.max_impact_parameter)
                })
                .collect();
            type Pick = fn(&erasure::montecarlo::Encounter, f64) -> f64;
            let picks: [(&str, Pick); 3] = [
                ("reduced kick", |e, k| e.delta_i / (k * e.mass / e.speed)),
                ("ln M", |e, _| e.mass.ln()),
                ("|b|", |e, _| e.impact_parameter),
            ];
            for (what, pick) in picks {
                let d = two_sample_ks(
                    fast.iter().map(|e| pick(e, scale)).collect(),
                    slow.iter().map(|e| pick(e, scale)).collect(),
                );
                let p = ks_p_value(d, N / 2);
                assert!(p > P_MIN, "{name} {kick:?} {what}: D = {d}, p = {p:e}");
            }
        }
    }
}
