//! Boxes of lattice indices and their arithmetic: the PCA, the interpenetration region and
//! the solve box are all [`LatticeBox`]es of the fixed element lattice (centres at
//! (i dx, j dy)), so that fields on different boxes map onto each other exactly.

use crate::fft_len::smooth_len;

/// A rectangle of lattice indices: columns i0..i0+nx, rows j0..j0+ny.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct LatticeBox {
    /// First column index.
    pub(super) i0: i64,
    /// First row index.
    pub(super) j0: i64,
    /// Columns.
    pub(super) nx: usize,
    /// Rows.
    pub(super) ny: usize,
}

impl LatticeBox {
    /// Number of elements nx ny.
    pub(super) fn elements(&self) -> usize {
        self.nx * self.ny
    }
}

/// Whether `pred` holds for any boundary element (index j * nx + i) of the box.
pub(super) fn boundary_any(b: &LatticeBox, pred: impl Fn(usize) -> bool) -> bool {
    let (nx, ny) = (b.nx, b.ny);
    (0..nx).any(|i| pred(i) || pred((ny - 1) * nx + i))
        || (0..ny).any(|j| pred(j * nx) || pred(j * nx + nx - 1))
}

/// The box enlarged by max(2, extent/4) on every side.
pub(super) fn grow_all(b: &LatticeBox) -> LatticeBox {
    let gx = (b.nx / 4).max(2);
    let gy = (b.ny / 4).max(2);
    LatticeBox {
        i0: b.i0 - gx as i64,
        j0: b.j0 - gy as i64,
        nx: b.nx + 2 * gx,
        ny: b.ny + 2 * gy,
    }
}

/// The box widened (about its centre) to sizes with prime factors 2, 3, 5.
pub(super) fn round_box(b: LatticeBox) -> LatticeBox {
    let (nx, ny) = (smooth_len(b.nx), smooth_len(b.ny));
    LatticeBox {
        i0: b.i0 - ((nx - b.nx) / 2) as i64,
        j0: b.j0 - ((ny - b.ny) / 2) as i64,
        nx,
        ny,
    }
}

/// Copy the overlap of a pressure field on box `from` into one on box `to`.
pub(super) fn map_pressure(from: &LatticeBox, p_from: &[f64], to: &LatticeBox, p_to: &mut [f64]) {
    let i_lo = from.i0.max(to.i0);
    let i_hi = (from.i0 + from.nx as i64).min(to.i0 + to.nx as i64);
    let j_lo = from.j0.max(to.j0);
    let j_hi = (from.j0 + from.ny as i64).min(to.j0 + to.ny as i64);
    for j in j_lo..j_hi {
        for i in i_lo..i_hi {
            p_to[((j - to.j0) as usize) * to.nx + (i - to.i0) as usize] =
                p_from[((j - from.j0) as usize) * from.nx + (i - from.i0) as usize];
        }
    }
}

/// Whether box `outer` contains box `inner`.
pub(super) fn contains(outer: &LatticeBox, inner: &LatticeBox) -> bool {
    inner.i0 >= outer.i0
        && inner.j0 >= outer.j0
        && inner.i0 + inner.nx as i64 <= outer.i0 + outer.nx as i64
        && inner.j0 + inner.ny as i64 <= outer.j0 + outer.ny as i64
}

/// Whether box `inner`, inside `outer`, reaches any side of it.
pub(super) fn reaches_boundary(inner: &LatticeBox, outer: &LatticeBox) -> bool {
    inner.i0 == outer.i0
        || inner.j0 == outer.j0
        || inner.i0 + inner.nx as i64 == outer.i0 + outer.nx as i64
        || inner.j0 + inner.ny as i64 == outer.j0 + outer.ny as i64
}

/// Whether lattice point (i, j) lies in the box.
pub(super) fn contains_point(b: &LatticeBox, i: i64, j: i64) -> bool {
    i >= b.i0 && j >= b.j0 && i < b.i0 + b.nx as i64 && j < b.j0 + b.ny as i64
}

/// Box `b` moved and cut to lie inside `region` (sizes at most the region's, which keeps
/// them smooth when both are).
pub(super) fn fit_inside(b: LatticeBox, region: &LatticeBox) -> LatticeBox {
    let (nx, ny) = (b.nx.min(region.nx), b.ny.min(region.ny));
    LatticeBox {
        i0: b.i0.clamp(region.i0, region.i0 + (region.nx - nx) as i64),
        j0: b.j0.clamp(region.j0, region.j0 + (region.ny - ny) as i64),
        nx,
        ny,
    }
}

/// Bounding box of the elements k (index j * nx + i) of box `b` for which `pred` holds;
/// `None` if none.
pub(super) fn bounding_box(b: &LatticeBox, pred: impl Fn(usize) -> bool) -> Option<LatticeBox> {
    let (mut imin, mut imax, mut jmin, mut jmax) = (usize::MAX, 0, usize::MAX, 0);
    // Row by row: the first element from the left and from the right for which `pred` holds
    // (the elements between them are not asked about).
    for j in 0..b.ny {
        let row = j * b.nx;
        let Some(first) = (0..b.nx).find(|&i| pred(row + i)) else {
            continue;
        };
        let last = (first..b.nx)
            .rev()
            .find(|&i| pred(row + i))
            .unwrap_or(first);
        imin = imin.min(first);
        imax = imax.max(last);
        jmin = jmin.min(j);
        jmax = j;
    }
    (imin != usize::MAX).then(|| LatticeBox {
        i0: b.i0 + imin as i64,
        j0: b.j0 + jmin as i64,
        nx: imax - imin + 1,
        ny: jmax - jmin + 1,
    })
}

/// Bounding box of the loaded elements (p > 0) of a field on box `b`; `None` if none.
pub(super) fn loaded_box(b: &LatticeBox, pressure: &[f64]) -> Option<LatticeBox> {
    bounding_box(b, |k| pressure[k] > 0.0)
}

/// The box widened by `m` elements on every side.
pub(super) fn widened(b: &LatticeBox, m: i64) -> LatticeBox {
    LatticeBox {
        i0: b.i0 - m,
        j0: b.j0 - m,
        nx: b.nx + 2 * m as usize,
        ny: b.ny + 2 * m as usize,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The row scan's bounding box equals the bounds of every element's index (the
    /// brute-force definition) on sparse, dense, single-element and empty patterns.
    #[test]
    fn bounding_box_bounds_every_selected_element() {
        let b = LatticeBox {
            i0: -7,
            j0: 3,
            nx: 13,
            ny: 9,
        };
        for modulus in [1, 2, 5, 17, 61, 200] {
            let pred = |k: usize| (k * 7919 + 13) % 211 < 211 / modulus;
            let picked: Vec<usize> = (0..b.elements()).filter(|&k| pred(k)).collect();
            let expected = (!picked.is_empty()).then(|| {
                let (is, js) = (
                    picked.iter().map(|k| k % b.nx),
                    picked.iter().map(|k| k / b.nx),
                );
                let (i_lo, i_hi) = (is.clone().min().unwrap(), is.max().unwrap());
                let (j_lo, j_hi) = (js.clone().min().unwrap(), js.max().unwrap());
                LatticeBox {
                    i0: b.i0 + i_lo as i64,
                    j0: b.j0 + j_lo as i64,
                    nx: i_hi - i_lo + 1,
                    ny: j_hi - j_lo + 1,
                }
            });
            assert_eq!(bounding_box(&b, pred), expected, "1 in {modulus}");
        }
        assert_eq!(
            bounding_box(&b, |k| k == 40),
            Some(LatticeBox {
                i0: -6,
                j0: 6,
                nx: 1,
                ny: 1
            })
        );
        assert_eq!(bounding_box(&b, |_| false), None);
    }
}
