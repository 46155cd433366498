//! The response table against the direct estimate, encounter by encounter: draws N encounters
//! from the fiducial D_II integrand (as `erasure kick-response --direct N`, with
//! `kick_response.samples = 256`, the shipped tables' setting), flies them, and compares their
//! own sum s^2/m with the table's R at each draw times i^2/m: in bins of b, u and M, near and
//! far from the table's nodes, with the nearest node's R (no interpolation) and with several
//! interpolations in b and M; and how heavy-tailed s^2/m is (the share of the largest).
//!
//! `cargo run --release --locked --example fold_at_draws -- N TABLE.json` (a `kick-response
//! --json` file of the fiducial host, e.g. data/kick_response_analytic.json).
use erasure::subhalo::KickFrame;
use erasure::subhalo::response::ResponseTable;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a[1].parse().unwrap();
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&a[2]).unwrap()).unwrap();
    let table: ResponseTable = serde_json::from_value(t["table"].clone()).unwrap();
    let s = erasure::scenario::load(None)
        .unwrap()
        .with_override("kick_response.samples", toml::Value::Integer(256))
        .unwrap();
    let r = erasure::report::direct_calibration::direct_calibration(&s, n, &|| {}).unwrap();
    let mut a: Vec<f64> = r
        .samples
        .iter()
        .map(|e| e.inertial.delta_i_sim.powi(2) / e.mean_square_impulse)
        .collect();
    let mut b: Vec<f64> = r
        .samples
        .iter()
        .map(|e| e.inertial.delta_i_impulse_measured.powi(2) / e.mean_square_impulse)
        .collect();
    let mut ratio: Vec<(f64, usize)> = r
        .samples
        .iter()
        .enumerate()
        .map(|(j, e)| {
            (
                e.inertial.delta_i_sim.powi(2)
                    / e.inertial.delta_i_impulse_measured.powi(2).max(1e-300),
                j,
            )
        })
        .collect();
    a.sort_by(|x, y| y.total_cmp(x));
    b.sort_by(|x, y| y.total_cmp(x));
    ratio.sort_by(|x, y| y.0.total_cmp(&x.0));
    let ta: f64 = a.iter().sum();
    let tb: f64 = b.iter().sum();
    for f in [1e-4, 1e-3, 1e-2, 0.1] {
        let k = (f * a.len() as f64) as usize;
        println!(
            "top {f}: s^2/m share {:.4}, i^2/m share {:.4}",
            a[..k].iter().sum::<f64>() / ta,
            b[..k].iter().sum::<f64>() / tb
        );
    }
    for &(q, j) in ratio.iter().take(8) {
        let e = &r.samples[j];
        println!(
            "s^2/i^2 = {q:.1}: M {:.2e} b {:.2} u {:.1} s^2/m {:.3e} i^2/m {:.3e}",
            e.mass,
            e.impact_parameter,
            e.speed,
            e.inertial.delta_i_sim.powi(2) / e.mean_square_impulse,
            e.inertial.delta_i_impulse_measured.powi(2) / e.mean_square_impulse
        );
    }
    // stratified: each nearest-node cell's read-out bias sum i^2/sum e^2 divides its own s^2
    {
        use std::collections::HashMap;
        let idx = |x: f64, nodes: &[f64]| -> usize {
            let l = x.ln();
            (0..nodes.len())
                .min_by(|&a, &b| {
                    (nodes[a].ln() - l)
                        .abs()
                        .total_cmp(&(nodes[b].ln() - l).abs())
                })
                .unwrap()
        };
        let mut bins: HashMap<(usize, usize, usize), (f64, f64, f64)> = HashMap::new();
        for e in &r.samples {
            let k = (
                idx(e.mass, &table.masses_msun),
                idx(e.impact_parameter, &table.impact_parameters_kpc),
                idx(e.speed, &table.speeds_km_s),
            );
            let m = e.mean_square_impulse;
            let v = bins.entry(k).or_insert((0.0, 0.0, 0.0));
            v.0 += e.inertial.delta_i_sim.powi(2) / m;
            v.1 += e.inertial.delta_i_impulse_measured.powi(2) / m;
            v.2 += e.inertial.delta_i_impulse.powi(2) / m;
        }
        let n = r.samples.len() as f64;
        let strat: f64 = bins.values().map(|v| v.0 * v.2 / v.1).sum::<f64>() / n;
        let a: f64 = bins.values().map(|v| v.0).sum::<f64>() / n;
        let b: f64 = bins.values().map(|v| v.1).sum::<f64>() / n;
        let c: f64 = bins.values().map(|v| v.2).sum::<f64>() / n;
        println!(
            "plain A/B = {:.5}, stratified sum(A_bin C_bin/B_bin) = {:.5}, A C/B = {:.5}, A = {a:.5}, B = {b:.5}, C = {c:.5}; bins {}",
            a / b,
            strat,
            a * c / b,
            bins.len()
        );
        // the read-out bias where D_cal lives
        let w: f64 = bins.values().map(|v| v.0 * v.1 / v.2).sum::<f64>()
            / bins.values().map(|v| v.0).sum::<f64>();
        println!("s^2-weighted read-out bias B/C = {w:.4}");
        // nearest-node R of the table against each bin's own sum s^2 / sum i^2
        let (nb, nu) = (table.impact_parameters_kpc.len(), table.speeds_km_s.len());
        let (mut ss, mut rn, mut ri) = (0.0, 0.0, 0.0);
        for e in &r.samples {
            let (i, j, k) = (
                idx(e.mass, &table.masses_msun),
                idx(e.impact_parameter, &table.impact_parameters_kpc),
                idx(e.speed, &table.speeds_km_s),
            );
            let m = e.mean_square_impulse;
            let i2 = e.inertial.delta_i_impulse_measured.powi(2) / m;
            ss += e.inertial.delta_i_sim.powi(2) / m;
            rn += table.response_inertial[(i * nb + j) * nu + k] * i2;
            ri += table.response(KickFrame::FixedCentre, e.mass, e.impact_parameter, e.speed) * i2;
        }
        println!(
            "sum s^2/m {ss:.4}, sum R_nearest i^2/m {rn:.4}, sum R_interpolated i^2/m {ri:.4}"
        );
        // interpolation variants: (log in M, log in b)
        let br = |nodes: &[f64], x: f64, log: bool| -> (usize, usize, f64) {
            let n = nodes.len();
            if x <= nodes[0] {
                return (0, 0, 0.0);
            }
            if x >= nodes[n - 1] {
                return (n - 1, n - 1, 0.0);
            }
            let j = nodes.partition_point(|&v| v <= x).min(n - 1);
            let i = j - 1;
            let w = if log {
                (x / nodes[i]).ln() / (nodes[j] / nodes[i]).ln()
            } else {
                (x - nodes[i]) / (nodes[j] - nodes[i])
            };
            (i, j, w)
        };
        for (lm, lb, lr_m, lr_b) in [
            (true, true, false, false),
            (true, true, false, true),
            (true, true, true, false),
            (true, true, true, true),
        ] {
            let mut tot = 0.0;
            for e in &r.samples {
                let (i0, i1, wm) = br(&table.masses_msun, e.mass, lm);
                let (j0, j1, wb) = br(&table.impact_parameters_kpc, e.impact_parameter, lb);
                let (k0, k1, _) = br(&table.speeds_km_s, e.speed, false);
                let node = |k: usize| {
                    let v = |i: usize, j: usize| table.response_inertial[(i * nb + j) * nu + k];
                    let f = |a: f64, b: f64, w: f64, lg: bool| {
                        if lg && a > 0.0 && b > 0.0 {
                            (a.ln() * (1.0 - w) + b.ln() * w).exp()
                        } else {
                            a * (1.0 - w) + b * w
                        }
                    };
                    let lo = f(v(i0, j0), v(i0, j1), wb, lr_b);
                    let hi = f(v(i1, j0), v(i1, j1), wb, lr_b);
                    f(lo, hi, wm, lr_m)
                };
                let rr = table.speed_hat(k0, e.speed) * node(k0)
                    + if k1 != k0 {
                        table.speed_hat(k1, e.speed) * node(k1)
                    } else {
                        0.0
                    };
                tot += rr * e.inertial.delta_i_impulse_measured.powi(2) / e.mean_square_impulse;
            }
            println!("ln R in M: {lr_m}, ln R in b: {lr_b}: sum R i^2/m {tot:.4}");
        }
        // Catmull-Rom in ln R over ln b (clamped between the bracketing nodes), ln R linear in ln M
        for clamp in [true, false] {
            let mut tot = 0.0;
            for e in &r.samples {
                let (i0, i1, wm) = br(&table.masses_msun, e.mass, true);
                let (j0, j1, t) = br(&table.impact_parameters_kpc, e.impact_parameter, true);
                let (k0, k1, _) = br(&table.speeds_km_s, e.speed, false);
                let node = |k: usize| {
                    let at_mass = |i: usize| {
                        let v = |j: usize| table.response_inertial[(i * nb + j) * nu + k];
                        if j0 == j1 {
                            return v(j0);
                        }
                        let (a, b) = (v(j0), v(j1));
                        let prev = if j0 > 0 { v(j0 - 1) } else { f64::NAN };
                        let next = if j1 + 1 < nb { v(j1 + 1) } else { f64::NAN };
                        if !(a > 0.0 && b > 0.0) {
                            return a * (1.0 - t) + b * t;
                        }
                        let (pa, pb) = (a.ln(), b.ln());
                        let ma = if prev > 0.0 {
                            0.5 * (pb - prev.ln())
                        } else {
                            pb - pa
                        };
                        let mb = if next > 0.0 {
                            0.5 * (next.ln() - pa)
                        } else {
                            pb - pa
                        };
                        let (t2, t3) = (t * t, t * t * t);
                        let mut p = (2.0 * t3 - 3.0 * t2 + 1.0) * pa
                            + (t3 - 2.0 * t2 + t) * ma
                            + (-2.0 * t3 + 3.0 * t2) * pb
                            + (t3 - t2) * mb;
                        if clamp {
                            p = p.clamp(pa.min(pb), pa.max(pb));
                        }
                        p.exp()
                    };
                    let (lo, hi) = (at_mass(i0), at_mass(i1));
                    if lo > 0.0 && hi > 0.0 {
                        (lo.ln() * (1.0 - wm) + hi.ln() * wm).exp()
                    } else {
                        lo * (1.0 - wm) + hi * wm
                    }
                };
                let rr = table.speed_hat(k0, e.speed) * node(k0)
                    + if k1 != k0 {
                        table.speed_hat(k1, e.speed) * node(k1)
                    } else {
                        0.0
                    };
                tot += rr * e.inertial.delta_i_impulse_measured.powi(2) / e.mean_square_impulse;
            }
            println!("Catmull-Rom ln R in ln b (clamp {clamp}), ln R in M: sum R i^2/m {tot:.4}");
        }
        let _ = nb;
    }
    // near the nodes in (ln b, ln u) against between them
    let near = |x: f64, nodes: &[f64]| -> f64 {
        // distance to the nearest node in units of the local log spacing
        let l = x.ln();
        let mut best = f64::INFINITY;
        for w in nodes.windows(2) {
            let (a, b) = (w[0].ln(), w[1].ln());
            if l >= a && l <= b {
                best = ((l - a).min(b - l)) / (b - a);
            }
        }
        best
    };
    for (lo, hi) in [(0.0, 0.15), (0.15, 0.35), (0.35, 0.51)] {
        let (mut ss, mut rr, mut cnt) = (0.0, 0.0, 0);
        for e in &r.samples {
            let db = near(e.impact_parameter, &table.impact_parameters_kpc);
            let du = near(e.speed, &table.speeds_km_s);
            let d = db.max(du);
            if !(d >= lo && d < hi) {
                continue;
            }
            let m = e.mean_square_impulse;
            let i2 = e.inertial.delta_i_impulse_measured.powi(2) / m;
            ss += e.inertial.delta_i_sim.powi(2) / m;
            rr += table.response(KickFrame::FixedCentre, e.mass, e.impact_parameter, e.speed) * i2;
            cnt += 1;
        }
        println!(
            "node distance [{lo}, {hi}) in both b and u: n = {cnt}, direct/table-at-draws = {:.4}",
            ss / rr
        );
    }
    let (mut ss, mut rr) = (0.0, 0.0);
    for e in &r.samples {
        if near(e.speed, &table.speeds_km_s) < 0.1 {
            let m = e.mean_square_impulse;
            let i2 = e.inertial.delta_i_impulse_measured.powi(2) / m;
            ss += e.inertial.delta_i_sim.powi(2) / m;
            rr += table.response(KickFrame::FixedCentre, e.mass, e.impact_parameter, e.speed) * i2;
        }
    }
    println!("u within 0.1 of a node: direct/table {:.4}", ss / rr);
    let (mut ss, mut rr) = (0.0, 0.0);
    for e in &r.samples {
        if near(e.impact_parameter, &table.impact_parameters_kpc) < 0.1 {
            let m = e.mean_square_impulse;
            let i2 = e.inertial.delta_i_impulse_measured.powi(2) / m;
            ss += e.inertial.delta_i_sim.powi(2) / m;
            rr += table.response(KickFrame::FixedCentre, e.mass, e.impact_parameter, e.speed) * i2;
        }
    }
    println!("b within 0.1 of a node: direct/table {:.4}", ss / rr);
    for lim in [0.1, 0.2, 0.5] {
        let (mut ss, mut rr, mut cnt) = (0.0, 0.0, 0);
        for e in &r.samples {
            let d = near(e.mass, &table.masses_msun)
                .max(near(e.impact_parameter, &table.impact_parameters_kpc))
                .max(near(e.speed, &table.speeds_km_s));
            if d < lim {
                let m = e.mean_square_impulse;
                let i2 = e.inertial.delta_i_impulse_measured.powi(2) / m;
                ss += e.inertial.delta_i_sim.powi(2) / m;
                rr += table.response(KickFrame::FixedCentre, e.mass, e.impact_parameter, e.speed)
                    * i2;
                cnt += 1;
            }
        }
        println!(
            "M, b, u all within {lim} of a node: n = {cnt}, direct/table {:.4}",
            ss / rr
        );
    }
    let (mut ss, mut rr) = (0.0, 0.0);
    for e in &r.samples {
        if near(e.mass, &table.masses_msun) < 0.1 {
            let m = e.mean_square_impulse;
            let i2 = e.inertial.delta_i_impulse_measured.powi(2) / m;
            ss += e.inertial.delta_i_sim.powi(2) / m;
            rr += table.response(KickFrame::FixedCentre, e.mass, e.impact_parameter, e.speed) * i2;
        }
    }
    println!("M within 0.1 of a node: direct/table {:.4}", ss / rr);
    // per bin: sum s^2/m, sum R_table i^2/m, sum i^2/m
    let bedges = [0.0, 0.25, 1.0, 2.5, 6.0, 12.0, 25.0, 60.0, 120.0, 211.0];
    let uedges = [0.0, 29.2, 69.0, 164.0, 252.0, 389.0, 599.0, 2000.0];
    let medges = [0.0, 3e8, 1e9, 3e9, 1e11];
    for (name, edges, key) in [
        ("b", &bedges[..], 0usize),
        ("u", &uedges[..], 1),
        ("M", &medges[..], 2),
    ] {
        println!("by {name}:");
        for w in edges.windows(2) {
            let (mut ss, mut rr, mut cnt) = (0.0, 0.0, 0);
            for e in &r.samples {
                let x = [e.impact_parameter, e.speed, e.mass][key];
                if x < w[0] || x >= w[1] {
                    continue;
                }
                let m = e.mean_square_impulse;
                let i2 = e.inertial.delta_i_impulse_measured.powi(2) / m;
                ss += e.inertial.delta_i_sim.powi(2) / m;
                rr += table.response(KickFrame::FixedCentre, e.mass, e.impact_parameter, e.speed)
                    * i2;
                cnt += 1;
            }
            let tot_i: f64 = r
                .samples
                .iter()
                .map(|e| e.inertial.delta_i_impulse_measured.powi(2) / e.mean_square_impulse)
                .sum();
            println!(
                "  [{:.3e}, {:.3e}): n = {cnt}, direct {:.4}, table-at-draws {:.4} (of D_imp units x B)",
                w[0],
                w[1],
                ss / tot_i,
                rr / tot_i
            );
        }
    }
}
