//! The analytic diffusion model's fiducial numbers (paper `sec:many_subhaloes`, Results;
//! DESIGN.md 2.4): plain CDM, v0 = 230 km/s, r_core = 0.1 kpc, Omega_p = 35 km/s/kpc, A = 0.02,
//! r_b = 1.6 kpc, Plummer r_8 = 1.62 kpc, f_s = 1, M = 1e5..1e10 M_sun, a0 = 3.26e-5 /M_sun,
//! m0 = 2.52e7 M_sun, alpha_DM = 1.9, sigma = 200 km/s, v_* = v_c(r_res), b_max = 210 kpc,
//! Einasto alpha = 0.678, r_-2 = 0.81 r200, r200 = 210 kpc, P normalised within r200.
//! Also the variants the validation report discusses. Runs in well under a second:
//!
//! ```text
//! cargo run --release --example analytic_fiducial
//! ```

use erasure::diffusion::{
    diffusion_coefficient, diffusion_coefficient_between, diffusion_strength, diffusion_time,
    free_diffusion_survival, rms_action_change,
};
use erasure::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use erasure::resonance::{Resonance, ResonanceOrder};
use erasure::subhalo::profile::hernquist_impact_integral_comparison;
use erasure::subhalo::{
    MassFunction, RadialDistribution, RadialNormalisation, RelativeVelocityLaw, SubhaloPopulation,
    SubhaloProfile,
};
use erasure::units;

fn main() {
    let halo = CoredLogHalo::new(230.0, 0.1);
    let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
    let res = Resonance::new(ResonanceOrder::COROTATION, &halo, &bar).unwrap();
    let pop = SubhaloPopulation {
        mass_function: MassFunction::aquarius_cdm(),
        radial: RadialDistribution::aquarius(RadialNormalisation::WithinR200),
        density_scale: 1.0,
        profile: SubhaloProfile::plummer(1.0),
        velocities: RelativeVelocityLaw {
            sigma: 200.0,
            star_speed: res.circular_velocity,
        },
        max_impact_parameter: 210.0,
    };
    let r = res.radius;
    let per_gyr = units::per_time_unit_to_per_gyr;
    println!("Fiducial CDM, co-rotation, corotation-normalised bar (DESIGN.md 2.1)");
    println!(
        "  r_res                 = {r:.4} kpc (exact root {:.4} kpc)",
        res.radius_exact
    );
    println!(
        "  v_* = v_c(r_res)      = {:.4} km/s",
        res.circular_velocity
    );
    println!("  epsilon               = {:.3} (km/s)^2", res.epsilon);
    println!("  Delta I_half          = {:.4} kpc km/s", res.half_width());
    println!(
        "  tau_lib               = {:.4} Gyr",
        units::to_gyr(res.libration_period())
    );
    let p = pop.radial.density(r);
    let all = RadialDistribution::aquarius(RadialNormalisation::AllSpace);
    println!("  P(r_res)              = {p:.6e} kpc^-3 (within r200)");
    println!(
        "  P(r_res) all space    = {:.6e} kpc^-3; within/all = {:.4}",
        all.density(r),
        p / all.density(r)
    );
    let law = pop.velocities;
    println!("  <u>                   = {:.4} km/s", law.mean_speed());
    println!(
        "  int f/u du            = {:.6e} s/km",
        law.inverse_speed_moment()
    );
    println!(
        "  V                     = {:.6e} s/km",
        law.velocity_integral()
    );
    println!(
        "  N_loc                 = {:.6e} kpc^-3",
        pop.local_number_density(r)
    );
    println!(
        "  Gamma                 = {:.4} encounters per Myr per star",
        units::per_time_unit_to_per_myr(pop.encounter_rate(r))
    );
    println!(
        "  B(1e8 M_sun)          = {:.6} (large-b_max limit {:.6})",
        pop.profile.impact_integral(1e8, 210.0),
        pop.profile.impact_integral_large_b_max_limit(1e8, 210.0)
    );
    let half = res.half_width();
    let tau = res.libration_period();
    let eight_gyr = units::from_gyr(8.0);
    for m_max in [1e7, 1e8, 1e9, 1e10] {
        let d = diffusion_coefficient(&res, &pop, m_max);
        let t = diffusion_time(half, d);
        println!(
            "  D_II(<{m_max:.0e} M_sun)  = {:.6e} kpc^2 (km/s)^2 per Gyr; t_diff = {:.4e} Gyr; \
             Delta = {:.3e}; Delta I_rms(8 Gyr) = {:.4} kpc km/s; free-diffusion survival at 8 Gyr = {:.4}",
            per_gyr(d),
            units::to_gyr(t),
            diffusion_strength(tau, t),
            rms_action_change(d, eight_gyr),
            free_diffusion_survival(d, half, eight_gyr),
        );
    }
    println!("  D_II per mass decade (kpc^2 (km/s)^2 per Gyr):");
    for dec in 5..10 {
        let (lo, hi) = (10f64.powi(dec), 10f64.powi(dec + 1));
        println!(
            "    [{lo:.0e}, {hi:.0e}] M_sun: {:.6e}",
            per_gyr(diffusion_coefficient_between(&res, &pop, lo, hi))
        );
    }

    println!("Variants (D_II(<1e10 M_sun), kpc^2 (km/s)^2 per Gyr, and t_diff, Gyr)");
    let report = |label: &str, res: &Resonance, pop: &SubhaloPopulation| {
        let d = diffusion_coefficient(res, pop, 1e10);
        println!(
            "  {label:<44} D = {:.6e}  t_diff = {:.4e}",
            per_gyr(d),
            units::to_gyr(diffusion_time(res.half_width(), d))
        );
    };
    report("fiducial", &res, &pop);
    for kev in [3.0, 5.0] {
        let m_hm = MassFunction::half_mode_mass(kev);
        let wdm = SubhaloPopulation {
            mass_function: MassFunction {
                half_mode_mass: Some(m_hm),
                ..pop.mass_function
            },
            ..pop
        };
        report(
            &format!("WDM {kev} keV (M_hm = {m_hm:.4e} M_sun)"),
            &res,
            &wdm,
        );
    }
    for s in [1.0 / 3.0, 1.0 / 6.0] {
        report(
            &format!("density_scale = {s:.4}"),
            &res,
            &SubhaloPopulation {
                density_scale: s,
                ..pop
            },
        );
    }
    report(
        "P normalised over all space",
        &res,
        &SubhaloPopulation { radial: all, ..pop },
    );
    report(
        "printed m0 = 2.25e7 M_sun",
        &res,
        &SubhaloPopulation {
            mass_function: MassFunction {
                pivot: 2.25e7,
                ..pop.mass_function
            },
            ..pop
        },
    );
    let hern_approx = SubhaloPopulation {
        profile: SubhaloProfile {
            scale_radius_at_1e8: 1.05,
            ..pop.profile
        },
        ..pop
    };
    report(
        "Plummer kick, Hernquist r_8 = 1.05 (paper App. A)",
        &res,
        &hern_approx,
    );
    report(
        "exact Hernquist impulse, r_8 = 1.05",
        &res,
        &SubhaloPopulation {
            profile: SubhaloProfile::hernquist(1.0),
            ..pop
        },
    );
    let printed_bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::AsPrinted, &halo);
    let res_printed = Resonance::new(ResonanceOrder::COROTATION, &halo, &printed_bar).unwrap();
    println!(
        "  as-printed bar: epsilon = {:.4e} (km/s)^2, Delta I_half = {:.4} kpc km/s, tau_lib = {:.4} Gyr",
        res_printed.epsilon,
        res_printed.half_width(),
        units::to_gyr(res_printed.libration_period())
    );
    report("as-printed bar (DESIGN.md 2.1)", &res_printed, &pop);
    for m_max in [1e7, 1e8, 1e9] {
        let d = diffusion_coefficient(&res_printed, &pop, m_max);
        println!(
            "    as-printed bar t_diff(<{m_max:.0e}) = {:.4e} Gyr",
            units::to_gyr(diffusion_time(res_printed.half_width(), d))
        );
    }

    println!("Exact Hernquist B(M) vs the paper's Plummer-kick approximation (r_8 = 1.05 kpc)");
    let h = SubhaloProfile::hernquist(1.0);
    for m in [1e5, 1e6, 1e7, 1e8, 1e9, 1e10] {
        let c = hernquist_impact_integral_comparison(&h, m, 210.0);
        println!(
            "  M = {m:.0e} M_sun: r_s = {:.4} kpc, B_exact = {:.6}, B_approx = {:.6}, relative difference = {:+.4}",
            c.scale_radius,
            c.exact,
            c.plummer_approximation,
            c.relative_difference()
        );
    }
}
