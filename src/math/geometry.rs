//! Pure geometry of an encounter: a point uniform on the unit disc (the impact point, the
//! azimuth of a direction) and an orthonormal basis of the plane perpendicular to a direction
//! (the encounter plane). Shared by the exact and hybrid samplers, the analytic tidal
//! quadratures and the kick-response grid, so that all of them build the same plane from the
//! same bits.

use nalgebra::Vector3;
use rand::{Rng, RngExt};

/// A point uniform on the unit disc by rejection from the square [-1, 1]^2 (acceptance pi/4,
/// exact): gives the radius sqrt(U) law and the uniform angle without trigonometry.
/// Returns (x, y, rho^2).
#[inline]
pub fn unit_disc_point<R: Rng + ?Sized>(rng: &mut R) -> (f64, f64, f64) {
    loop {
        let x = 2.0 * rng.random::<f64>() - 1.0;
        let y = 2.0 * rng.random::<f64>() - 1.0;
        let r2 = x * x + y * y;
        if r2 < 1.0 && r2 > 0.0 {
            return (x, y, r2);
        }
    }
}

/// An orthonormal pair perpendicular to the unit vector n, branch-free and without trigonometry
/// (Duff, Burgess, Christensen, Hery, Kensler, Liani & Villemin 2017, Listing 3).
#[inline]
pub fn perpendicular_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let sign = 1.0_f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vector3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vector3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::star_stream;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn perpendicular_basis_is_orthonormal() {
        let mut rng = star_stream(1, 0);
        for _ in 0..1000 {
            let v = Vector3::new(
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            )
            .normalize();
            let (a, b) = perpendicular_basis(&v);
            for (p, q, want) in [
                (a, a, 1.0),
                (b, b, 1.0),
                (a, b, 0.0),
                (a, v, 0.0),
                (b, v, 0.0),
            ] {
                assert!((p.dot(&q) - want).abs() < 1e-12);
            }
        }
    }
}
