//! Contouring on a grid: the cell edges around a heatmap's nodes, and the segments of a contour
//! line by marching squares.

/// The cell edges around grid nodes for a [`Heatmap`]: midpoints between neighbours (geometric
/// where `log`), the ends half a spacing beyond the first and last nodes.
pub fn cell_edges(nodes: &[f64], log: bool) -> Vec<f64> {
    let n = nodes.len();
    if n == 0 {
        return Vec::new();
    }
    if n == 1 {
        let v = nodes[0];
        return if log {
            vec![v / 1.5, v * 1.5]
        } else {
            vec![v - 0.5, v + 0.5]
        };
    }
    let mid = |a: f64, b: f64| if log { (a * b).sqrt() } else { 0.5 * (a + b) };
    let mut e = Vec::with_capacity(n + 1);
    let first = if log {
        nodes[0] * (nodes[0] / nodes[1]).sqrt()
    } else {
        nodes[0] - 0.5 * (nodes[1] - nodes[0])
    };
    e.push(first);
    e.extend(nodes.windows(2).map(|w| mid(w[0], w[1])));
    e.push(if log {
        nodes[n - 1] * (nodes[n - 1] / nodes[n - 2]).sqrt()
    } else {
        nodes[n - 1] + 0.5 * (nodes[n - 1] - nodes[n - 2])
    });
    e
}

/// Marching squares: the segments of the contour z = `level` of a field sampled at the nodes
/// (x[i], y[j]), `z[j][i]`. On each cell the crossing points on its edges are found by linear
/// interpolation of z (geometric in x or y where `log_x`/`log_y`: the axis is drawn in log
/// coordinates); a saddle cell (opposite corners on the same side) is resolved by the mean of
/// its corners. Cells with a non-finite corner are skipped.
pub fn contour_segments(
    x: &[f64],
    y: &[f64],
    z: &[Vec<f64>],
    level: f64,
    log_x: bool,
    log_y: bool,
) -> Vec<[(f64, f64); 2]> {
    let lerp = |a: f64, b: f64, t: f64, log: bool| {
        if log {
            a * (b / a).powf(t)
        } else {
            a + t * (b - a)
        }
    };
    let mut out = Vec::new();
    for j in 0..y.len().saturating_sub(1) {
        for i in 0..x.len().saturating_sub(1) {
            let (Some(r0), Some(r1)) = (z.get(j), z.get(j + 1)) else {
                continue;
            };
            // corners counter-clockwise from (i, j)
            let c = [
                (x[i], y[j], r0.get(i).copied().unwrap_or(f64::NAN)),
                (x[i + 1], y[j], r0.get(i + 1).copied().unwrap_or(f64::NAN)),
                (
                    x[i + 1],
                    y[j + 1],
                    r1.get(i + 1).copied().unwrap_or(f64::NAN),
                ),
                (x[i], y[j + 1], r1.get(i).copied().unwrap_or(f64::NAN)),
            ];
            if c.iter().any(|p| !p.2.is_finite()) {
                continue;
            }
            let above: Vec<bool> = c.iter().map(|p| p.2 >= level).collect();
            // the crossing on edge k (corner k to corner k+1), if its ends differ
            let cross = |k: usize| -> Option<(f64, f64)> {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                if above[k] == above[(k + 1) % 4] {
                    return None;
                }
                let t = (level - a.2) / (b.2 - a.2);
                Some((lerp(a.0, b.0, t, log_x), lerp(a.1, b.1, t, log_y)))
            };
            let pts: Vec<(usize, (f64, f64))> =
                (0..4).filter_map(|k| cross(k).map(|p| (k, p))).collect();
            match pts.len() {
                2 => out.push([pts[0].1, pts[1].1]),
                4 => {
                    let centre = c.iter().map(|p| p.2).sum::<f64>() / 4.0 >= level;
                    // centre on corner 0's side: corners 0 and 2 join through the centre and
                    // corners 1 and 3 are cut off; else corners 0 and 2 are.
                    if centre == above[0] {
                        out.push([pts[0].1, pts[1].1]);
                        out.push([pts[2].1, pts[3].1]);
                    } else {
                        out.push([pts[3].1, pts[0].1]);
                        out.push([pts[1].1, pts[2].1]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::contour_segments;

    /// The contour r = 1 of z = x^2 + y^2 on a 41 x 41 grid over [-2, 2]^2: every segment end
    /// lies within the interpolation error (h^2/8 times the curvature, h = 0.1: < 0.02) of the
    /// circle, the segments add up to its length 2 pi within 1%, and a level outside the data
    /// gives none.
    #[test]
    fn contour_of_a_paraboloid_is_the_circle() {
        let nodes: Vec<f64> = (0..41).map(|i| -2.0 + 0.1 * i as f64).collect();
        let z: Vec<Vec<f64>> = nodes
            .iter()
            .map(|&y| nodes.iter().map(|&x| x * x + y * y).collect())
            .collect();
        let segs = contour_segments(&nodes, &nodes, &z, 1.0, false, false);
        assert!(segs.len() > 40);
        let mut length = 0.0;
        for [a, b] in &segs {
            for p in [a, b] {
                let r = (p.0 * p.0 + p.1 * p.1).sqrt();
                assert!((r - 1.0).abs() < 0.02, "{p:?} at r = {r}");
            }
            length += ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
        }
        assert!(
            (length / (2.0 * std::f64::consts::PI) - 1.0).abs() < 0.01,
            "{length}"
        );
        assert!(contour_segments(&nodes, &nodes, &z, 100.0, false, false).is_empty());
    }
}
