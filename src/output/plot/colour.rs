//! Colours: the colour-blind-safe line palette, the heatmaps' colour scales, and where a
//! heatmap's value falls in its colour range.

use super::model::{COLOUR_WHITE, ColourScale, Heatmap};
use plotters::style::{RGBColor, WHITE};

/// Colour-blind-safe palette (Okabe & Ito 2008), then black.
const PALETTE: [RGBColor; 8] = [
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(204, 121, 167),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

pub(super) fn colour(i: usize) -> RGBColor {
    if i == COLOUR_WHITE {
        return WHITE;
    }
    PALETTE[i % PALETTE.len()]
}

/// The colour of a line in a legend: white drawn light grey, so that it shows on the legend's
/// white box.
pub(super) fn legend_colour(i: usize) -> RGBColor {
    if i == COLOUR_WHITE {
        RGBColor(190, 190, 190)
    } else {
        colour(i)
    }
}

/// Viridis (matplotlib's default map; van der Walt & Smith 2015), 8 control points, and a
/// blue-white-red diverging map (after ColorBrewer's RdBu), interpolated linearly in RGB.
const VIRIDIS: [(u8, u8, u8); 8] = [
    (68, 1, 84),
    (70, 50, 127),
    (54, 92, 141),
    (39, 127, 143),
    (31, 162, 136),
    (74, 194, 110),
    (160, 219, 57),
    (254, 232, 37),
];
const DIVERGING: [(u8, u8, u8); 5] = [
    (33, 102, 172),
    (146, 197, 222),
    (247, 247, 247),
    (244, 165, 130),
    (178, 24, 43),
];

/// The colour at f in [0, 1] (clamped) of a colour scale.
pub fn scale_colour(scale: ColourScale, f: f64) -> RGBColor {
    let stops: &[(u8, u8, u8)] = match scale {
        ColourScale::Viridis => &VIRIDIS,
        ColourScale::Diverging => &DIVERGING,
    };
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = f * (stops.len() - 1) as f64;
    let i = (pos.floor() as usize).min(stops.len() - 2);
    let t = pos - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + t * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (stops[i], stops[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Heatmap {
    /// The colour range: `range`, or the finite (log: positive) data range.
    pub fn colour_range(&self) -> Option<(f64, f64)> {
        if let Some(r) = self.range {
            return Some(r);
        }
        let (lo, hi) = self
            .values
            .iter()
            .flatten()
            .filter(|v| v.is_finite() && (!self.log || **v > 0.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        (lo.is_finite() && hi.is_finite()).then(|| {
            if hi > lo {
                (lo, hi)
            } else if self.log {
                (lo / 2.0, lo * 2.0)
            } else {
                (lo - 0.5, hi + 0.5)
            }
        })
    }

    /// Where v falls in the colour range, 0..1 (log: in log v); None for a blank cell.
    pub(super) fn fraction(&self, v: f64, (lo, hi): (f64, f64)) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return None;
        }
        Some(if self.log {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{ColourScale, scale_colour};

    #[test]
    fn colour_scales_run_from_end_to_end() {
        let v = |f| scale_colour(ColourScale::Viridis, f);
        assert_eq!((v(0.0).0, v(0.0).1, v(0.0).2), (68, 1, 84));
        assert_eq!((v(1.0).0, v(1.0).1, v(1.0).2), (254, 232, 37));
        assert_eq!(v(2.0), v(1.0));
        let d = scale_colour(ColourScale::Diverging, 0.5);
        assert_eq!((d.0, d.1, d.2), (247, 247, 247));
    }
}
