//! Love's influence coefficients (Love 1929; Johnson, Contact Mechanics, eq. 3.25): the normal
//! surface displacement of elastic half-spaces under a uniform pressure on a rectangle.
//!
//! For a uniform pressure p on the rectangle |xi| <= a, |eta| <= b, the combined normal
//! displacement of the two bodies at (x, y) is
//!
//! ```text
//! u(x, y) = p / (pi E*) * integral over the rectangle of dxi deta / sqrt((x-xi)^2 + (y-eta)^2)
//!         = p / (pi E*) * [ F(x+a, y+b) - F(x+a, y-b) - F(x-a, y+b) + F(x-a, y-b) ],
//! F(X, Y) = X asinh(Y/|X|) + Y asinh(X/|Y|),
//! ```
//!
//! with 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (two equal steels: twice one body's
//! (1 - nu^2)/E). F differs from Johnson's logarithmic form X ln(Y + r) + Y ln(X + r) only by
//! functions of X alone and of Y alone, which cancel in the four-corner sum; the asinh form
//! has no cancellation when X or Y is negative and is exactly 0 on X = 0 or Y = 0.

/// The four-corner primitive F(X, Y) = X asinh(Y/|X|) + Y asinh(X/|Y|) of 1/r.
fn corner(x: f64, y: f64) -> f64 {
    let mut f = 0.0;
    if x != 0.0 {
        f += x * (y / x.abs()).asinh();
    }
    if y != 0.0 {
        f += y * (x / y.abs()).asinh();
    }
    f
}

/// Integral of 1/r over the rectangle |xi| <= half_x, |eta| <= half_y seen from (x, y), in m:
/// the geometric part of Love's solution (the displacement per unit pressure times pi E*).
pub fn rectangle_integral_m(x_m: f64, y_m: f64, half_x_m: f64, half_y_m: f64) -> f64 {
    corner(x_m + half_x_m, y_m + half_y_m)
        - corner(x_m + half_x_m, y_m - half_y_m)
        - corner(x_m - half_x_m, y_m + half_y_m)
        + corner(x_m - half_x_m, y_m - half_y_m)
}

/// Influence coefficients of a uniform grid of rectangular elements (dx along x, dy along y):
/// `coefficient(di, dj)` is the combined normal displacement in m at the centre of element
/// (i + di, j + dj) per Pa of uniform pressure on element (i, j), Love's formula divided by
/// pi E*. Tabulated for |di| < nx, |dj| < ny.
#[derive(Debug, Clone)]
pub struct InfluenceTable {
    nx: usize,
    ny: usize,
    /// Coefficients for di, dj >= 0 (the kernel is even in both), index dj * nx + di, in m/Pa.
    values_m_per_pa: Vec<f64>,
}

impl InfluenceTable {
    /// Table for an nx × ny grid with element sizes dx × dy (m) and contact modulus E* (Pa).
    pub fn new(nx: usize, ny: usize, dx_m: f64, dy_m: f64, contact_modulus_pa: f64) -> Self {
        let factor = 1.0 / (std::f64::consts::PI * contact_modulus_pa);
        let mut values_m_per_pa = Vec::with_capacity(nx * ny);
        for dj in 0..ny {
            for di in 0..nx {
                let x = di as f64 * dx_m;
                let y = dj as f64 * dy_m;
                values_m_per_pa.push(factor * rectangle_integral_m(x, y, 0.5 * dx_m, 0.5 * dy_m));
            }
        }
        Self {
            nx,
            ny,
            values_m_per_pa,
        }
    }

    /// The table of an nx × ny grid with the same elements, copied from this one's leading
    /// block (nx, ny no larger than this table's).
    pub fn leading(&self, nx: usize, ny: usize) -> Self {
        assert!(
            nx <= self.nx && ny <= self.ny,
            "leading block larger than the table"
        );
        let mut values_m_per_pa = Vec::with_capacity(nx * ny);
        for dj in 0..ny {
            values_m_per_pa.extend_from_slice(&self.row(dj)[..nx]);
        }
        Self {
            nx,
            ny,
            values_m_per_pa,
        }
    }

    /// Grid size (nx, ny) the table covers.
    pub fn size(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Displacement in m per Pa at offset (di, dj) elements; |di| < nx, |dj| < ny.
    pub fn coefficient(&self, di: isize, dj: isize) -> f64 {
        self.values_m_per_pa[dj.unsigned_abs() * self.nx + di.unsigned_abs()]
    }

    /// The coefficients K(di, dj) for di = 0..nx at the row offset |dj| < ny.
    pub fn row(&self, dj: usize) -> &[f64] {
        &self.values_m_per_pa[dj * self.nx..(dj + 1) * self.nx]
    }

    /// The displacement in m at the centre of the element at offset (di0, dj0) elements from
    /// the first element of a patch of element pressures `p_pa` (Pa, row-major, rows of
    /// `nx`): the direct sum u = sum_ij K(di0 - i, dj0 - j) p_ij, one element of A p. Every
    /// offset reached, |di0 - i| and |dj0 - j|, must lie in the table.
    pub fn displacement_at_m(&self, di0: i64, dj0: i64, nx: usize, p_pa: &[f64]) -> f64 {
        let mut u = 0.0;
        for (j, row_p) in p_pa.chunks_exact(nx).enumerate() {
            u += self.row_sum(di0, dj0 - j as i64, row_p);
        }
        u
    }

    /// Whether a partial sum of [`InfluenceTable::displacement_at_m`]'s rows for `patch`,
    /// lowered by [`PARTIAL_SUM_MARGIN`], satisfies `enough` (a test that holds for every
    /// value above the one it first holds for, such as u >= u_min): the rows are summed
    /// nearest to the point first, and `enough` is asked after each. Every value asked about
    /// is at most the value `displacement_at_m(di0, dj0, patch.nx, patch.p_pa)` returns, so
    /// `true` proves that `enough` holds for it, without summing the far rows. Proof: every
    /// term K p is >= 0 (p >= 0 by [`NonNegativePatch`]; Love's coefficients are integrals
    /// of 1/r > 0), and a sum of n >= 1 nonnegative rounded products, in any order, is its
    /// exact value times (1 + theta) with |theta| <= gamma_n = n u / (1 - n u), u = 2^-53
    /// (Higham, Accuracy and Stability of Numerical Algorithms, 2002, lemma 3.1 and section
    /// 3.1; gamma_n < 4.8e-7 for the fewer than 2^32 terms of a patch); the exact partial sum
    /// is at most the exact full one, and (1 + gamma_n)(1 - 1e-6)(1 + u) < 1 - gamma_n (the
    /// last factor the lowering's own rounding). `false` when no partial sum satisfied
    /// `enough`.
    pub fn partial_displacement_satisfies(
        &self,
        di0: i64,
        dj0: i64,
        patch: &NonNegativePatch,
        enough: impl Fn(f64) -> bool,
    ) -> bool {
        let (nx, p_pa) = (patch.nx, patch.p_pa);
        let ny = p_pa.len() / nx;
        let near = dj0.clamp(0, ny as i64 - 1) as usize;
        let row = |j: usize| &p_pa[j * nx..(j + 1) * nx];
        let mut u = self.row_sum(di0, dj0 - near as i64, row(near));
        if enough(u * (1.0 - PARTIAL_SUM_MARGIN)) {
            return true;
        }
        for d in 1..ny {
            for j in [near.checked_sub(d), Some(near + d).filter(|&j| j < ny)]
                .into_iter()
                .flatten()
            {
                u += self.row_sum(di0, dj0 - j as i64, row(j));
                if enough(u * (1.0 - PARTIAL_SUM_MARGIN)) {
                    return true;
                }
            }
        }
        false
    }

    /// sum_i K(di0 - i, dj) p_i over one row of pressures `row_p` at row offset dj.
    fn row_sum(&self, di0: i64, dj: i64, row_p: &[f64]) -> f64 {
        let nx = row_p.len();
        let c = self.row(dj.unsigned_abs() as usize);
        if di0 < 0 {
            // Every column to the right of the point: K(i - di0), increasing offsets.
            let s = di0.unsigned_abs() as usize;
            dot(&c[s..s + nx], row_p)
        } else if di0 as usize >= nx {
            // Every column to the left: K(di0 - i), decreasing offsets.
            let d = di0 as usize;
            dot_rev(&c[d + 1 - nx..=d], row_p)
        } else {
            let d = di0 as usize;
            dot_rev(&c[..=d], &row_p[..=d]) + dot(&c[1..nx - d], &row_p[d + 1..])
        }
    }
}

/// A patch of element pressures (Pa, row-major, rows of `nx`) checked to be >= 0, nonempty
/// and of fewer than 2^32 elements: the condition of
/// [`InfluenceTable::partial_displacement_satisfies`]'s bound.
#[derive(Debug, Clone, Copy)]
pub struct NonNegativePatch<'a> {
    nx: usize,
    p_pa: &'a [f64],
}

impl<'a> NonNegativePatch<'a> {
    /// The patch `p_pa` with rows of `nx`; `None` unless it has whole rows (at least one),
    /// fewer than 2^32 elements and no negative or NaN pressure.
    pub fn new(nx: usize, p_pa: &'a [f64]) -> Option<Self> {
        let whole = nx > 0 && !p_pa.is_empty() && p_pa.len().is_multiple_of(nx);
        (whole && (p_pa.len() as u64) < 1 << 32 && p_pa.iter().all(|&p| p >= 0.0))
            .then_some(Self { nx, p_pa })
    }
}

/// The relative amount by which [`InfluenceTable::partial_displacement_satisfies`] lowers its
/// partial sums: above twice the rounding bound gamma_n of any sum of fewer than 2^32 terms.
pub const PARTIAL_SUM_MARGIN: f64 = 1e-6;

/// sum_i c_i p_i over equal-length slices, in four interleaved partial sums (vectorised).
fn dot(c: &[f64], p: &[f64]) -> f64 {
    let ((cc, ct), (pc, pt)) = (c.as_chunks::<4>(), p.as_chunks::<4>());
    let mut acc = [0.0; 4];
    for (a, b) in cc.iter().zip(pc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    acc.iter().sum::<f64>() + ct.iter().zip(pt).map(|(a, b)| a * b).sum::<f64>()
}

/// sum_i c_(n-1-i) p_i over equal-length slices (c reversed), as [`dot`].
fn dot_rev(c: &[f64], p: &[f64]) -> f64 {
    let ((ch, cc), (pc, pt)) = (c.as_rchunks::<4>(), p.as_chunks::<4>());
    let mut acc = [0.0; 4];
    for (a, b) in cc.iter().rev().zip(pc) {
        for l in 0..4 {
            acc[l] += a[3 - l] * b[l];
        }
    }
    acc.iter().sum::<f64>() + ch.iter().rev().zip(pt).map(|(a, b)| a * b).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct sum at points left of, right of, above, inside and below a 5 × 3 patch
    /// equals the sum of the tabulated coefficients term by term (1e-14 relative: 15
    /// positive terms summed in another order err by at most 15 ulp of the sum), and the
    /// pressures of a symmetric patch give symmetric displacements.
    #[test]
    fn displacement_at_is_the_sum_of_the_coefficients() {
        let table = InfluenceTable::new(12, 9, 0.5e-3, 0.4e-3, 1.15e11);
        let (nx, ny) = (5, 3);
        let p: Vec<f64> = (0..nx * ny)
            .map(|k| 1e8 * (1 + (k * 7) % 5) as f64)
            .collect();
        for (di0, dj0) in [(-4, 1), (9, 0), (2, -3), (3, 1), (0, 5), (-1, -2), (6, 4)] {
            let mut direct = 0.0;
            for j in 0..ny {
                for i in 0..nx {
                    direct += table
                        .coefficient(di0 as isize - i as isize, dj0 as isize - j as isize)
                        * p[j * nx + i];
                }
            }
            let u = table.displacement_at_m(di0, dj0, nx, &p);
            assert!(
                (u - direct).abs() <= 1e-14 * direct,
                "({di0}, {dj0}): {u} vs {direct}"
            );
        }
        let uniform = vec![1e8; nx * ny];
        let left = table.displacement_at_m(-3, 1, nx, &uniform);
        let right = table.displacement_at_m(nx as i64 + 2, 1, nx, &uniform);
        assert!((left - right).abs() <= 1e-14 * left, "{left} vs {right}");
    }

    /// The partial row sums never exceed the full direct sum (the bound the gap check's skip
    /// relies on): for points around and inside a patch of nonnegative pressures (with zero
    /// rows and columns, as a loaded box has), a test u >= the full sum itself is never
    /// satisfied by a partial sum, a test u >= 0.999 of it always is (the rows carry every
    /// term); the values asked about grow row by row, one per row, the last within twice the
    /// margin below the full sum. A negative pressure or a partial row gives no patch.
    #[test]
    fn partial_sums_are_lower_bounds_of_the_direct_sum() {
        let table = InfluenceTable::new(40, 30, 0.5e-3, 0.4e-3, 1.15e11);
        let (nx, ny) = (11, 8);
        let p: Vec<f64> = (0..nx * ny)
            .map(|k| {
                let (i, j) = (k % nx, k / nx);
                if i == 0 || j == ny - 1 || (k * 31) % 7 == 0 {
                    0.0
                } else {
                    1e8 * (1 + (k * 13) % 9) as f64
                }
            })
            .collect();
        let patch = NonNegativePatch::new(nx, &p).expect("nonnegative");
        let points = [
            (-4, 1),
            (15, 0),
            (2, -3),
            (3, 4),
            (0, 12),
            (-1, -2),
            (20, 25),
        ];
        for (di0, dj0) in points {
            let u = table.displacement_at_m(di0, dj0, nx, &p);
            assert!(u > 0.0);
            let asked = std::cell::RefCell::new(Vec::new());
            let never = |v: f64| {
                asked.borrow_mut().push(v);
                v >= u
            };
            assert!(!table.partial_displacement_satisfies(di0, dj0, &patch, never));
            let asked = asked.into_inner();
            assert_eq!(asked.len(), ny, "({di0}, {dj0}): one question per row");
            assert!(asked.windows(2).all(|w| w[0] <= w[1]) && asked[ny - 1] < u);
            assert!(asked[ny - 1] >= u * (1.0 - 2.0 * PARTIAL_SUM_MARGIN));
            assert!(table.partial_displacement_satisfies(di0, dj0, &patch, |v| v >= 0.999 * u));
        }
        let mut negative = p.clone();
        negative[5] = -1.0;
        assert!(NonNegativePatch::new(nx, &negative).is_none());
        assert!(NonNegativePatch::new(nx, &p[..nx * ny - 1]).is_none());
    }

    /// Composite Gauss–Legendre rule (5 points per panel) on [lo, hi].
    fn gauss(lo: f64, hi: f64, panels: usize, f: &dyn Fn(f64) -> f64) -> f64 {
        const X: [f64; 5] = [
            0.0,
            -0.538_469_310_105_683,
            0.538_469_310_105_683,
            -0.906_179_845_938_664,
            0.906_179_845_938_664,
        ];
        const W: [f64; 5] = [
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
            0.236_926_885_056_189,
        ];
        let h = (hi - lo) / panels as f64;
        let mut s = 0.0;
        for k in 0..panels {
            let c = lo + (k as f64 + 0.5) * h;
            for (x, w) in X.iter().zip(W) {
                s += w * f(c + 0.5 * h * x);
            }
        }
        0.5 * h * s
    }

    /// Integral of 1/r over a rectangle [0, X] × [0, Y] with the singular point at its
    /// origin corner, in polar coordinates: the radial integral is exact, and with u = tan t
    /// the angular ones become int_0^(Y/X) X / sqrt(1 + u^2) du + int_0^(X/Y) Y / sqrt(1 + u^2) du,
    /// smooth 1-D integrals.
    fn corner_rectangle(x: f64, y: f64) -> f64 {
        if x == 0.0 || y == 0.0 {
            return 0.0;
        }
        let f = |u: f64| 1.0 / (1.0 + u * u).sqrt();
        x * gauss(0.0, y / x, 400, &f) + y * gauss(0.0, x / y, 400, &f)
    }

    /// The same integral by direct quadrature, independent of the closed form: for a point
    /// inside or on the edge of the element the rectangle is split at the point into four corner rectangles
    /// (polar quadrature); for a point outside, plain 2-D composite Gauss (smooth integrand).
    fn numerical(x: f64, y: f64, a: f64, b: f64) -> f64 {
        if x.abs() <= a && y.abs() <= b {
            corner_rectangle(a - x, b - y)
                + corner_rectangle(a + x, b - y)
                + corner_rectangle(a - x, b + y)
                + corner_rectangle(a + x, b + y)
        } else {
            gauss(-a, a, 40, &|xi| {
                gauss(-b, b, 40, &|eta| {
                    1.0 / ((x - xi).powi(2) + (y - eta).powi(2)).sqrt()
                })
            })
        }
    }

    /// Centre of a square element of side 2a: 8 a ln(1 + sqrt 2) exactly (Johnson eq. 3.25
    /// at the origin); and the table applies the material factor 1/(pi E*) with E* of two
    /// equal steels, E / (2 (1 - nu^2)). Tolerance: rounding only.
    #[test]
    fn square_centre_value_is_exact() {
        let a = 0.25e-3;
        let exact = 8.0 * a * (1.0 + 2f64.sqrt()).ln();
        let v = rectangle_integral_m(0.0, 0.0, a, a);
        assert!((v - exact).abs() < 1e-15 * exact, "{v} vs {exact}");
        let e_star = 210.0e9 / (2.0 * (1.0 - 0.09));
        let table = InfluenceTable::new(3, 3, 2.0 * a, 2.0 * a, e_star);
        let c = table.coefficient(0, 0);
        let expected = exact * 2.0 * (1.0 - 0.09) / (std::f64::consts::PI * 210.0e9);
        assert!((c - expected).abs() < 1e-14 * expected);
    }

    /// Off-centre points inside, on the edge of and outside a rectangular element, against the
    /// independent quadrature: 1e-9 relative (the quadratures converge to about 1e-12 with 40
    /// panels of 5 points; at 0.6 element sizes away the 2-D rule's integrand is smooth).
    #[test]
    fn off_centre_values_match_numerical_integration() {
        let (a, b) = (0.4e-3, 0.25e-3);
        let points = [
            (0.1e-3, 0.05e-3),
            (-0.3e-3, 0.2e-3),
            (0.39e-3, -0.24e-3),
            (0.4e-3, 0.0),
            (1.0e-3, 0.3e-3),
            (-2.5e-3, -4.0e-3),
            (0.0, 0.9e-3),
            (30.0e-3, 1.0e-3),
        ];
        for (x, y) in points {
            let closed = rectangle_integral_m(x, y, a, b);
            let quad = numerical(x, y, a, b);
            assert!(
                (closed - quad).abs() < 1e-9 * quad,
                "({x}, {y}): {closed} vs {quad}"
            );
        }
        // Far field: a point load 4ab / r (the Boussinesq limit), to O((size / r)^2).
        let r = 0.1;
        let far = rectangle_integral_m(r, 0.0, a, b);
        assert!((far - 4.0 * a * b / r).abs() < 1e-4 * far);
    }

    /// The table is even in both offsets and matches the formula at the element centres.
    #[test]
    fn table_is_symmetric() {
        let t = InfluenceTable::new(4, 3, 0.5e-3, 0.3e-3, 1.0e11);
        for (di, dj) in [(1, 2), (3, 0), (2, 1)] {
            let v = t.coefficient(di, dj);
            assert_eq!(v, t.coefficient(-di, dj));
            assert_eq!(v, t.coefficient(di, -dj));
            let direct =
                rectangle_integral_m(di as f64 * 0.5e-3, dj as f64 * 0.3e-3, 0.25e-3, 0.15e-3)
                    / (std::f64::consts::PI * 1.0e11);
            assert!((v - direct).abs() < 1e-15 * direct);
        }
    }
}
