//! The attainable set `{G u : u_min ≤ u ≤ u_max}` of a box of commands under a linear map `G`
//! (d×k) is a zonotope: the Minkowski sum of the segments `[g_j u_min,j, g_j u_max,j]`.
//!
//! - Support function: `h(n) = max_u n·(G u) = Σ_j max(n·g_j u_min,j, n·g_j u_max,j)`, attained
//!   at `u_j = u_max,j` where `n·g_j > 0` and `u_min,j` where `n·g_j < 0`.
//! - Facets (the set full-dimensional): every hyperplane spanned by `d − 1` linearly independent
//!   generators gives two facets, normals `±n` with `n ⊥` those generators and offsets `h(±n)`;
//!   there are no others. Several subsets can span one hyperplane (parallel generators, or more
//!   than `d − 1` generators in one hyperplane): the normals are deduplicated.
//! - Shrinking the box to `[u_min + s r, u_max − s r]`, `r = u_max − u_min`, keeps the generator
//!   directions, hence the facet normals, and lowers each offset by `s Σ_j |n·g_j| r_j`. A point
//!   `w` is realisable with every command at least a fraction `s` of its range from its bounds iff
//!   `n_i·w ≤ h_i − s Σ_j |n_i·g_j| r_j` for every facet `i`: the margin and ray casts below are
//!   exact closed forms over the facet list.
//!
//! For the vehicle's wrench set `G = B` (d = 6, coordinates N and N m, vehicle frame, about its
//! centre of mass); for the attainable moment set (Durham) `G` is `B`'s torque rows (d = 3, N m).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::AnalysisError;
use crate::Effectiveness;

/// The largest number of generator subsets `C(k, d − 1)` [`Zonotope::facets`] enumerates: 6-D
/// wrench sets up to 16 actuators (`C(16, 5) = 4368`), 3-D torque sets up to 100.
pub const MAX_SUBSETS: u128 = 5000;

/// Unit generators whose generalised cross product is shorter than this are dependent.
pub const INDEPENDENCE_TOL: f64 = 1e-10;

/// Two unit normals closer than this (Euclidean) are one facet direction.
pub const NORMAL_TOL: f64 = 1e-9;

/// Relative tolerance of the membership and ray tests over facets, times the facet's
/// [`Zonotope::scale`].
pub const FACET_RTOL: f64 = 1e-9;

/// A box of commands mapped by a matrix: `{G u : lower ≤ u ≤ upper}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Zonotope {
    /// `G`, d×k: the set's coordinates per unit command (for a vehicle's wrench set, `B`: N and
    /// N m per command unit).
    pub generators: DMatrix<f64>,
    /// `u_min`, command units.
    pub lower: DVector<f64>,
    /// `u_max`, command units.
    pub upper: DVector<f64>,
}

/// One facet `{x : normal · x = offset}` of a full-dimensional polytope, which lies in
/// `normal · x ≤ offset`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Facet {
    /// Outward unit normal, in the set's coordinates (for the 6-D wrench set a unit vector of
    /// the mixed space `(N, N, N, N m, N m, N m)`; for torque sets dimensionless).
    pub normal: Vec<f64>,
    /// Offset, the support value along `normal` (6-D: mixed N / N m; torque sets: N m).
    pub offset: f64,
}

impl Facet {
    /// `offset − normal · x`: non-negative inside.
    pub fn slack(&self, x: &[f64]) -> f64 {
        self.offset - dot(&self.normal, x)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// `C(n, r)`, saturating.
pub fn binomial(n: usize, r: usize) -> u128 {
    if r > n {
        return 0;
    }
    let r = r.min(n - r);
    (0..r).fold(1u128, |c, i| {
        c.saturating_mul((n - i) as u128) / (i as u128 + 1)
    })
}

/// Calls `f` on every `r`-subset of `0..n`, in lexicographic order.
fn for_each_subset(n: usize, r: usize, mut f: impl FnMut(&[usize])) {
    if r > n {
        return;
    }
    let mut idx: Vec<usize> = (0..r).collect();
    loop {
        f(&idx);
        let mut i = r;
        while i > 0 && idx[i - 1] == i - 1 + n - r {
            i -= 1;
        }
        if i == 0 {
            return;
        }
        idx[i - 1] += 1;
        for j in i..r {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// A vector orthogonal to the `d − 1` columns of `m` (d×(d−1)): the generalised cross product,
/// `n_i = (−1)^i det(m without row i)`; zero iff the columns are dependent.
fn orthogonal_complement(m: &DMatrix<f64>) -> DVector<f64> {
    let d = m.nrows();
    DVector::from_fn(d, |i, _| {
        let minor = m.clone().remove_row(i);
        let det = if minor.nrows() == 0 {
            1.0
        } else {
            minor.determinant()
        };
        if i % 2 == 0 { det } else { -det }
    })
}

impl Zonotope {
    /// Checks dimensions, finite entries and `lower ≤ upper`.
    pub fn new(
        generators: DMatrix<f64>,
        lower: DVector<f64>,
        upper: DVector<f64>,
    ) -> Result<Self, AnalysisError> {
        let k = generators.ncols();
        if generators.nrows() < 2 {
            return Err(AnalysisError::Invalid {
                field: "generators".into(),
                reason: format!("need at least 2 rows, got {}", generators.nrows()),
            });
        }
        if lower.len() != k || upper.len() != k {
            return Err(AnalysisError::Invalid {
                field: "bounds".into(),
                reason: format!("need {k} entries each"),
            });
        }
        if let Some(v) = generators.iter().find(|v| !v.is_finite()) {
            return Err(AnalysisError::Invalid {
                field: "generators".into(),
                reason: format!("has a non-finite entry ({v})"),
            });
        }
        for j in 0..k {
            if !(lower[j].is_finite() && upper[j].is_finite() && lower[j] <= upper[j]) {
                return Err(AnalysisError::Invalid {
                    field: format!("bounds[{j}]"),
                    reason: format!(
                        "need finite lower <= upper, got [{}, {}]",
                        lower[j], upper[j]
                    ),
                });
            }
        }
        Ok(Self {
            generators,
            lower,
            upper,
        })
    }

    /// The vehicle's attainable wrench set `{B u}` (d = 6: N and N m, vehicle frame, about its
    /// centre of mass).
    pub fn wrench_set(e: &Effectiveness) -> Self {
        Self {
            generators: DMatrix::from_column_slice(6, e.len(), e.matrix.as_slice()),
            lower: e.lower.clone(),
            upper: e.upper.clone(),
        }
    }

    /// The projection of the wrench set onto the torque axes, whatever the force (d = 3, N m):
    /// Durham's attainable moment set of the torque rows of `B`.
    pub fn torque_projection(e: &Effectiveness) -> Self {
        Self {
            generators: DMatrix::from_fn(3, e.len(), |i, j| e.matrix[(i + 3, j)]),
            lower: e.lower.clone(),
            upper: e.upper.clone(),
        }
    }

    /// The dimension `d`.
    pub fn dim(&self) -> usize {
        self.generators.nrows()
    }

    /// The number of generators `k`.
    pub fn len(&self) -> usize {
        self.generators.ncols()
    }

    /// Whether there are no generators (the set is the origin).
    pub fn is_empty(&self) -> bool {
        self.generators.ncols() == 0
    }

    /// `n · g_j` for every generator.
    fn projections(&self, n: &[f64]) -> Vec<f64> {
        self.generators
            .column_iter()
            .map(|g| dot(g.as_slice(), n))
            .collect()
    }

    /// The support value `h(n) = max n · (G u)` over the box (units of the coordinates times
    /// those of `n`). `n` need not be unit.
    pub fn support(&self, n: &[f64]) -> f64 {
        self.projections(n)
            .iter()
            .enumerate()
            .map(|(j, a)| (a * self.lower[j]).max(a * self.upper[j]))
            .sum()
    }

    /// Commands attaining [`Self::support`]: `u_max` where `n·g_j > 0`, `u_min` where `< 0`, the
    /// middle of the range where `= 0` (command units).
    pub fn support_commands(&self, n: &[f64]) -> DVector<f64> {
        let a = self.projections(n);
        DVector::from_fn(self.len(), |j, _| {
            if a[j] > 0.0 {
                self.upper[j]
            } else if a[j] < 0.0 {
                self.lower[j]
            } else {
                0.5 * (self.lower[j] + self.upper[j])
            }
        })
    }

    /// `Σ_j |n·g_j| max(|u_min,j|, |u_max,j|)`: the size of the terms in `h(n)`, the scale of
    /// the tolerances over facets.
    pub fn scale(&self, n: &[f64]) -> f64 {
        self.projections(n)
            .iter()
            .enumerate()
            .map(|(j, a)| a.abs() * self.lower[j].abs().max(self.upper[j].abs()))
            .sum()
    }

    /// `Σ_j |n·g_j| (u_max,j − u_min,j)`: how fast the offset along `n` falls as the box
    /// shrinks by a fraction of each range from both ends (twice the support's half-width).
    pub fn shrink_rate(&self, n: &[f64]) -> f64 {
        self.projections(n)
            .iter()
            .enumerate()
            .map(|(j, a)| a.abs() * (self.upper[j] - self.lower[j]))
            .sum()
    }

    /// Every facet, deduplicated: for each hyperplane spanned by `d − 1` independent
    /// generators, in the lexicographic order of the first subset spanning it, the normal `n`
    /// (unit, first entry above 1e-6 in magnitude positive) then `−n`, offsets `h(±n)`.
    ///
    /// Refused when the generators do not span the space (the set has no facets in `R^d`) or
    /// when `C(k, d − 1)` exceeds [`MAX_SUBSETS`].
    pub fn facets(&self) -> Result<Vec<Facet>, AnalysisError> {
        let (d, k) = (self.dim(), self.len());
        let subsets = binomial(k, d - 1);
        if subsets > MAX_SUBSETS {
            return Err(AnalysisError::TooManyGenerators {
                what: format!("facets of a {d}-D zonotope"),
                generators: k,
                dim: d,
                subsets,
                max: MAX_SUBSETS,
            });
        }
        let rank = self
            .generators
            .clone()
            .svd(false, false)
            .rank(crate::vehicle::RANK_RTOL * self.generators.amax());
        if rank < d {
            return Err(AnalysisError::Invalid {
                field: "generators".into(),
                reason: format!("span rank {rank} < {d}: the set has no facets in R^{d}"),
            });
        }
        // Unit generators; zero ones span nothing.
        let units: Vec<Option<DVector<f64>>> = self
            .generators
            .column_iter()
            .map(|g| {
                let n = g.norm();
                (n > 0.0).then(|| g / n)
            })
            .collect();
        let mut normals: Vec<DVector<f64>> = Vec::new();
        let mut m = DMatrix::zeros(d, d - 1);
        for_each_subset(k, d - 1, |subset| {
            for (c, &j) in subset.iter().enumerate() {
                match &units[j] {
                    Some(u) => m.set_column(c, u),
                    None => return,
                }
            }
            let n = orthogonal_complement(&m);
            let len = n.norm();
            if len <= INDEPENDENCE_TOL {
                return;
            }
            let mut n = n / len;
            if let Some(first) = n.iter().find(|v| v.abs() > 1e-6)
                && *first < 0.0
            {
                n = -n;
            }
            if !normals.iter().any(|q| (q - &n).norm() < NORMAL_TOL) {
                normals.push(n);
            }
        });
        let mut facets = Vec::with_capacity(2 * normals.len());
        for n in normals {
            for s in [1.0, -1.0] {
                let normal: Vec<f64> = n.iter().map(|v| v * s).collect();
                let offset = self.support(&normal);
                facets.push(Facet { normal, offset });
            }
        }
        Ok(facets)
    }

    /// The largest fraction `s` of every command's range that can be kept from both of its
    /// bounds while realising `point` exactly, from the facets: `min_i (h_i − n_i·w) / ρ_i`,
    /// `ρ_i` the [`Self::shrink_rate`]. Negative when `point` lies outside the set (then `−s`
    /// is how far the box must grow); at most 1/2 (the centre of the box).
    pub fn margin_from_facets(&self, facets: &[Facet], point: &[f64]) -> f64 {
        facets
            .iter()
            .map(|f| f.slack(point) / self.shrink_rate(&f.normal))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether `point` lies in the set, to [`FACET_RTOL`] of each facet's scale.
    pub fn contains(&self, facets: &[Facet], point: &[f64]) -> bool {
        facets
            .iter()
            .all(|f| f.slack(point) >= -FACET_RTOL * self.scale(&f.normal))
    }

    /// The largest `t ≥ 0` with `origin + t direction` in the set, from the facets:
    /// `min over n_i·d > 0 of (h_i − n_i·origin) / (n_i·d)`. `None` when `origin` is outside
    /// (to [`FACET_RTOL`]); `t` is in units of the coordinates per unit of `direction`. Refused
    /// when no facet stops the ray (an incomplete list).
    pub fn ray_from_facets(
        &self,
        facets: &[Facet],
        origin: &[f64],
        direction: &[f64],
    ) -> Result<Option<f64>, AnalysisError> {
        if direction.iter().all(|v| *v == 0.0) || direction.iter().any(|v| !v.is_finite()) {
            return Err(AnalysisError::Invalid {
                field: "direction".into(),
                reason: format!("must be finite and non-zero, got {direction:?}"),
            });
        }
        if !self.contains(facets, origin) {
            return Ok(None);
        }
        let length = dot(direction, direction).sqrt();
        let t = facets
            .iter()
            .filter_map(|f| {
                let rate = dot(&f.normal, direction);
                (rate > 1e-12 * length).then(|| f.slack(origin) / rate)
            })
            .fold(f64::INFINITY, f64::min);
        if !t.is_finite() {
            return Err(AnalysisError::Invalid {
                field: "facets".into(),
                reason: format!("do not bound the set along {direction:?}"),
            });
        }
        Ok(Some(t.max(0.0)))
    }
}
