//! Spatial-vector algebra (Featherstone, "Rigid Body Dynamics Algorithms",
//! ch. 2) with every quantity in base-frame coordinates about the base origin.
//! Motion vectors are [omega; v_O], force vectors [n_O; f].

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// `[a]x`: a x b = skew(a) b.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

fn angular(v: &Vector6<f64>) -> Vector3<f64> {
    v.fixed_rows::<3>(0).into_owned()
}

fn linear(v: &Vector6<f64>) -> Vector3<f64> {
    v.fixed_rows::<3>(3).into_owned()
}

/// Motion cross product v x (Featherstone (2.31)): [[w x, 0], [v x, w x]].
pub fn crm(v: &Vector6<f64>) -> Matrix6<f64> {
    let (w, l) = (skew(&angular(v)), skew(&linear(v)));
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&l);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m
}

/// Force cross product v x* = -(v x)' (Featherstone (2.32)).
pub fn crf(v: &Vector6<f64>) -> Matrix6<f64> {
    -crm(v).transpose()
}

/// The matrix bar(h) with bar(h) v = v x* h, for h = [n; f]:
/// [[-n x, -f x], [-f x, 0]] (skew-symmetric).
pub fn crf_bar(h: &Vector6<f64>) -> Matrix6<f64> {
    let (n, f) = (skew(&angular(h)), skew(&linear(h)));
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-n));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-f));
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-f));
    m
}

/// Spatial inertia about the base origin of a body with mass m, centre of
/// mass c and rotational inertia about the centre of mass `ic` (all in base
/// coordinates) (Featherstone (2.63)): [[ic + m cx cx', m cx], [m cx', m 1]].
pub fn spatial_inertia(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = skew(c);
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic + m * cx * cx.transpose()));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * cx));
    out.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(m * cx.transpose()));
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(m * Matrix3::identity()));
    out
}

/// The body Coriolis matrix of Echeandia & Wensing (2021),
/// B(I, v) = ½ (v x* I - I v x + bar(I v)), for which dI/dt - 2B is skew.
pub fn body_coriolis(inertia: &Matrix6<f64>, v: &Vector6<f64>) -> Matrix6<f64> {
    0.5 * (crf(v) * inertia - inertia * crm(v) + crf_bar(&(inertia * v)))
}
