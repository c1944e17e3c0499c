//! Sections of a zonotope through a point, exactly, from its facets: fix every coordinate but
//! two (a polygon) or three (a polyhedron) at those of the point. Each facet `n·x ≤ h` of the
//! zonotope becomes the half-plane (half-space) `n_free · y ≤ h − n_fixed · x_fixed` of the
//! section, and the section is their intersection, computed by clipping a box that holds the
//! zonotope's projection (Sutherland–Hodgman, face by face in 3-D).
//!
//! [`torque_set_at_force`] is the 3-D attainable torque set of a vehicle at a given force (N m,
//! vehicle frame, about its centre of mass): `{τ : [f; τ] attainable}`; a slice of the wrench
//! set, not a zonotope itself for more than six actuators.

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use super::{AnalysisError, Facet, Zonotope};

/// Points closer than this fraction of the box's diagonal are one point.
const MERGE_RTOL: f64 = 1e-9;

/// A convex polygon: a 2-D section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Section2 {
    /// The two free coordinates' indices in the zonotope's space (for the wrench set, 3 and 4:
    /// roll and pitch torque).
    pub axes: [usize; 2],
    /// Vertices, counter-clockwise in `(axes[0], axes[1])` coordinates (the zonotope's units,
    /// N m for torques).
    pub vertices: Vec<[f64; 2]>,
}

impl Section2 {
    /// The enclosed area (units squared, e.g. N² m²).
    pub fn area(&self) -> f64 {
        let v = &self.vertices;
        let n = v.len();
        0.5 * (0..n)
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % n]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
    }
}

/// One facet of a 3-D section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionFacet {
    /// Outward unit normal (dimensionless).
    pub normal: [f64; 3],
    /// Offset, the support value along `normal` (the coordinates' unit, N m for torques).
    pub offset: f64,
    /// The facet's vertices, counter-clockwise seen from outside.
    pub vertices: Vec<[f64; 3]>,
}

/// A convex polyhedron: a 3-D section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Section3 {
    /// The three free coordinates' indices (for the torque set, 3, 4, 5).
    pub axes: [usize; 3],
    /// Its facets, each one plane of positive area, in the order their planes were met.
    pub facets: Vec<SectionFacet>,
    /// Its vertices, each once, sorted lexicographically.
    pub vertices: Vec<[f64; 3]>,
}

/// The half-spaces of the section in the free coordinates: `(normal, offset)`, `normal` unit.
/// Facets with no free component must hold at the point, else the section is empty.
fn half_spaces<const N: usize>(
    z: &Zonotope,
    facets: &[Facet],
    point: &[f64],
    axes: [usize; N],
    what: &str,
) -> Result<Vec<([f64; N], f64)>, AnalysisError> {
    let d = z.dim();
    if point.len() != d {
        return Err(AnalysisError::Invalid {
            field: "point".into(),
            reason: format!("needs {d} coordinates, got {}", point.len()),
        });
    }
    if let Some(i) = (0..d).find(|&i| !point[i].is_finite()) {
        return Err(AnalysisError::Invalid {
            field: format!("point[{i}]"),
            reason: format!("is not finite ({})", point[i]),
        });
    }
    for (a, &i) in axes.iter().enumerate() {
        if i >= d || axes[..a].contains(&i) {
            return Err(AnalysisError::Invalid {
                field: "axes".into(),
                reason: format!("need {N} distinct indices below {d}, got {axes:?}"),
            });
        }
    }
    let mut out: Vec<([f64; N], f64)> = Vec::new();
    for f in facets {
        let mut free = [0.0; N];
        for (a, &i) in axes.iter().enumerate() {
            free[a] = f.normal[i];
        }
        let fixed: f64 = (0..d)
            .filter(|i| !axes.contains(i))
            .map(|i| f.normal[i] * point[i])
            .sum();
        let c = f.offset - fixed;
        let len = free.iter().map(|v| v * v).sum::<f64>().sqrt();
        let tol = super::zonotope::FACET_RTOL * z.scale(&f.normal);
        if len <= 1e-9 {
            if c < -tol {
                return Err(AnalysisError::Unattainable {
                    what: what.into(),
                    reason: format!(
                        "the fixed coordinates violate a facet by {:.3e} (normal {:?})",
                        -c, f.normal
                    ),
                });
            }
            continue;
        }
        let n = free.map(|v| v / len);
        let c = c / len;
        // One half-space per direction: keep the tightest.
        match out.iter_mut().find(|(m, _)| {
            m.iter()
                .zip(&n)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
                < super::zonotope::NORMAL_TOL
        }) {
            Some(existing) => existing.1 = existing.1.min(c),
            None => out.push((n, c)),
        }
    }
    Ok(out)
}

/// `[lo, hi]` along each free axis: the zonotope's support, padded by 1 % of the largest span
/// (so that no box face coincides with a facet).
fn bounding_box<const N: usize>(z: &Zonotope, axes: [usize; N]) -> [[f64; 2]; N] {
    let mut b = [[0.0; 2]; N];
    let mut span: f64 = 0.0;
    for (a, &i) in axes.iter().enumerate() {
        let mut e = vec![0.0; z.dim()];
        e[i] = 1.0;
        let hi = z.support(&e);
        e[i] = -1.0;
        let lo = -z.support(&e);
        b[a] = [lo, hi];
        span = span.max(hi - lo);
    }
    let pad = 0.01 * span + f64::MIN_POSITIVE;
    b.map(|[lo, hi]| [lo - pad, hi + pad])
}

fn diagonal<const N: usize>(b: &[[f64; 2]; N]) -> f64 {
    b.iter()
        .map(|[lo, hi]| (hi - lo) * (hi - lo))
        .sum::<f64>()
        .sqrt()
}

/// The 2-D section of `z` through `point` along `axes`, from `z`'s `facets`
/// ([`Zonotope::facets`]). Refused as [`AnalysisError::Unattainable`] when it is empty or has
/// no area.
pub fn section2(
    z: &Zonotope,
    facets: &[Facet],
    point: &[f64],
    axes: [usize; 2],
) -> Result<Section2, AnalysisError> {
    let what = format!("the section through {point:?} along axes {axes:?}");
    let planes = half_spaces(z, facets, point, axes, &what)?;
    let b = bounding_box(z, axes);
    let eps = MERGE_RTOL * diagonal(&b);
    let mut poly: Vec<Vector2<f64>> = vec![
        Vector2::new(b[0][0], b[1][0]),
        Vector2::new(b[0][1], b[1][0]),
        Vector2::new(b[0][1], b[1][1]),
        Vector2::new(b[0][0], b[1][1]),
    ];
    for (n, c) in planes {
        let n = Vector2::from(n);
        let dist = |p: &Vector2<f64>| n.dot(p) - c;
        let m = poly.len();
        let mut out = Vec::with_capacity(m + 1);
        for i in 0..m {
            let (a, b) = (poly[i], poly[(i + 1) % m]);
            let (da, db) = (dist(&a), dist(&b));
            let (ain, bin) = (da <= eps, db <= eps);
            if ain {
                out.push(a);
            }
            if ain != bin && ((ain && da < -eps) || (bin && db < -eps)) {
                out.push(a + (b - a) * (da / (da - db)));
            }
        }
        poly = dedup_cycle(out, eps);
        if poly.len() < 3 {
            return Err(AnalysisError::Unattainable {
                what,
                reason: "the section is empty or has no area".into(),
            });
        }
    }
    let s = Section2 {
        axes,
        vertices: poly.iter().map(|p| [p.x, p.y]).collect(),
    };
    if s.area() <= eps * eps {
        return Err(AnalysisError::Unattainable {
            what,
            reason: "the section has no area".into(),
        });
    }
    Ok(s)
}

/// Drops consecutive points (cyclically) closer than `eps`.
fn dedup_cycle<const D: usize>(
    points: Vec<nalgebra::SVector<f64, D>>,
    eps: f64,
) -> Vec<nalgebra::SVector<f64, D>> {
    let mut out: Vec<nalgebra::SVector<f64, D>> = Vec::with_capacity(points.len());
    for p in points {
        if out.last().is_none_or(|q| (p - q).norm() > eps) {
            out.push(p);
        }
    }
    while out.len() > 1 && (out[0] - out[out.len() - 1]).norm() <= eps {
        out.pop();
    }
    out
}

/// A face of the polyhedron being clipped.
struct Face {
    normal: Vector3<f64>,
    offset: f64,
    points: Vec<Vector3<f64>>,
    from_box: bool,
}

/// Orders coplanar points counter-clockwise about `normal`, merging those closer than `eps`.
fn order_about(
    mut points: Vec<Vector3<f64>>,
    normal: &Vector3<f64>,
    eps: f64,
) -> Vec<Vector3<f64>> {
    let mut unique: Vec<Vector3<f64>> = Vec::with_capacity(points.len());
    for p in points.drain(..) {
        if !unique.iter().any(|q| (p - q).norm() <= eps) {
            unique.push(p);
        }
    }
    if unique.len() < 3 {
        return unique;
    }
    let centre = unique.iter().sum::<Vector3<f64>>() / unique.len() as f64;
    let helper = if normal.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = normal.cross(&helper).normalize();
    let v = normal.cross(&u);
    let mut keyed: Vec<(f64, Vector3<f64>)> = unique
        .into_iter()
        .map(|p| {
            let r = p - centre;
            (r.dot(&v).atan2(r.dot(&u)), p)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
    keyed.into_iter().map(|(_, p)| p).collect()
}

fn polygon_area(points: &[Vector3<f64>], normal: &Vector3<f64>) -> f64 {
    let n = points.len();
    if n < 3 {
        return 0.0;
    }
    0.5 * (1..n - 1)
        .map(|i| {
            (points[i] - points[0])
                .cross(&(points[i + 1] - points[0]))
                .dot(normal)
        })
        .sum::<f64>()
}

/// The 3-D section of `z` through `point` along `axes`, from `z`'s `facets`. Refused as
/// [`AnalysisError::Unattainable`] when it is empty or flat.
pub fn section3(
    z: &Zonotope,
    facets: &[Facet],
    point: &[f64],
    axes: [usize; 3],
) -> Result<Section3, AnalysisError> {
    let what = format!("the section through {point:?} along axes {axes:?}");
    let planes = half_spaces(z, facets, point, axes, &what)?;
    let b = bounding_box(z, axes);
    let eps = MERGE_RTOL * diagonal(&b);
    let corner = |i: usize| Vector3::new(b[0][i & 1], b[1][(i >> 1) & 1], b[2][(i >> 2) & 1]);
    let mut faces: Vec<Face> = Vec::new();
    for axis in 0..3 {
        for side in 0..2 {
            let mut normal = Vector3::zeros();
            normal[axis] = if side == 1 { 1.0 } else { -1.0 };
            let points = (0..8)
                .filter(|&i| (i >> axis) & 1 == side)
                .map(corner)
                .collect();
            faces.push(Face {
                normal,
                offset: if side == 1 { b[axis][1] } else { -b[axis][0] },
                points: order_about(points, &normal, eps),
                from_box: true,
            });
        }
    }
    for (n, c) in planes {
        let n = Vector3::from(n);
        let dist = |p: &Vector3<f64>| n.dot(p) - c;
        if faces
            .iter()
            .all(|f| f.points.iter().all(|p| dist(p) <= eps))
        {
            continue; // redundant
        }
        let mut cap = Vec::new();
        let mut kept = Vec::with_capacity(faces.len() + 1);
        for face in faces.drain(..) {
            let m = face.points.len();
            let mut out = Vec::with_capacity(m + 1);
            for i in 0..m {
                let (a, b) = (face.points[i], face.points[(i + 1) % m]);
                let (da, db) = (dist(&a), dist(&b));
                let (ain, bin) = (da <= eps, db <= eps);
                if ain {
                    out.push(a);
                    if da >= -eps {
                        cap.push(a);
                    }
                }
                if ain != bin && ((ain && da < -eps) || (bin && db < -eps)) {
                    let p = a + (b - a) * (da / (da - db));
                    out.push(p);
                    cap.push(p);
                }
            }
            let out = dedup_cycle(out, eps);
            if out.len() >= 3 && polygon_area(&out, &face.normal) > eps * eps {
                kept.push(Face {
                    points: out,
                    ..face
                });
            }
        }
        let cap = order_about(cap, &n, eps);
        if cap.len() >= 3 && polygon_area(&cap, &n) > eps * eps {
            kept.push(Face {
                normal: n,
                offset: c,
                points: cap,
                from_box: false,
            });
        }
        faces = kept;
        if faces.len() < 4 {
            return Err(AnalysisError::Unattainable {
                what,
                reason: "the section is empty or flat".into(),
            });
        }
    }
    if faces.iter().any(|f| f.from_box) {
        return Err(AnalysisError::Invalid {
            field: "facets".into(),
            reason: "do not bound the section (incomplete facet list)".into(),
        });
    }
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    for f in &faces {
        for p in &f.points {
            if !vertices
                .iter()
                .any(|q| (Vector3::from(*q) - p).norm() <= eps)
            {
                vertices.push([p.x, p.y, p.z]);
            }
        }
    }
    vertices.sort_by(|a, b| {
        a[0].total_cmp(&b[0])
            .then(a[1].total_cmp(&b[1]))
            .then(a[2].total_cmp(&b[2]))
    });
    Ok(Section3 {
        axes,
        facets: faces
            .into_iter()
            .map(|f| SectionFacet {
                normal: [f.normal.x, f.normal.y, f.normal.z],
                offset: f.offset,
                vertices: f.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
            })
            .collect(),
        vertices,
    })
}

/// The attainable torque set at the force `force` (N, vehicle frame): `{τ : [force; τ] ∈
/// {B u}}`, N m, from the wrench set's facets ([`Zonotope::wrench_set`], [`Zonotope::facets`]).
pub fn torque_set_at_force(
    wrench_set: &Zonotope,
    facets: &[Facet],
    force: &Vector3<f64>,
) -> Result<Section3, AnalysisError> {
    if wrench_set.dim() != 6 {
        return Err(AnalysisError::Invalid {
            field: "wrench_set".into(),
            reason: format!("must be 6-D, got {}-D", wrench_set.dim()),
        });
    }
    section3(
        wrench_set,
        facets,
        &[force.x, force.y, force.z, 0.0, 0.0, 0.0],
        [3, 4, 5],
    )
}
