//! Shape index and curvedness (Koenderink & van Doorn; paper §IV-B, eq. 2).

use std::f64::consts::FRAC_2_PI;

use super::quadric::Curvatures;

/// Shape index in [−1, 1], +1 for a convex cap seen with its outward normal (design.md).
///
/// Eq. 2, Si = −(2/π)·atan((κmax+κmin)/(κmax−κmin)), is written for the eigenvalues of the
/// Hessian of w measured along the normal, which are negative on a convex cap. Our κ are the
/// negated eigenvalues (positive convex, see [`Curvatures::from_quadric`]), and the negation
/// also swaps min and max, so in our κ the same quantity reads
/// Si = +(2/π)·atan((κmax+κmin)/(κmax−κmin)).
///
/// Defined values: a planar patch has Si = 0; an umbilic one (κmax − κmin below tolerance)
/// has Si = ±1 by the sign of the mean curvature.
pub fn shape_index(k: &Curvatures) -> f64 {
    if k.planar {
        return 0.0;
    }
    let sum = k.kappa_max + k.kappa_min;
    if k.umbilic {
        return if sum >= 0.0 { 1.0 } else { -1.0 };
    }
    FRAC_2_PI * (sum / (k.kappa_max - k.kappa_min)).atan()
}

/// Curvedness √((κmin² + κmax²)/2) (1/m); 0 for a planar patch.
pub fn curvedness(k: &Curvatures) -> f64 {
    if k.planar {
        return 0.0;
    }
    (0.5 * (k.kappa_min * k.kappa_min + k.kappa_max * k.kappa_max)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn k(kmin: f64, kmax: f64) -> Curvatures {
        Curvatures {
            kappa_min: kmin,
            kappa_max: kmax,
            dir_min: Vector2::x(),
            umbilic: false,
            planar: false,
        }
    }

    #[test]
    fn reference_shapes() {
        // Cylinder (convex): κ = (0, 1/r) → +0.5; concave cylinder → −0.5; saddle → 0;
        // nearly umbilic convex → → +1.
        assert!((shape_index(&k(0.0, 20.0)) - 0.5).abs() < 1e-12);
        assert!((shape_index(&k(-20.0, 0.0)) + 0.5).abs() < 1e-12);
        assert!(shape_index(&k(-20.0, 20.0)).abs() < 1e-12);
        assert!(shape_index(&k(20.0, 20.0 + 1e-9)) > 0.999_999);
        assert!((curvedness(&k(-20.0, 20.0)) - 20.0).abs() < 1e-12);
    }
}
