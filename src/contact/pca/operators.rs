//! The FFT operators of one solver, one per PCA size: built once per size and kept, sharing
//! the FFT plans (one per transform length) and the influence coefficients (one table, the
//! largest grid's, of which every size takes the leading block: K(di, dj) does not depend on
//! the grid's size).

use super::OPERATOR_CACHE_ELEMENTS;
use crate::contact::cg_fft::{FftInfluence, FftPlans};
use crate::contact::influence::InfluenceTable;
use std::collections::HashMap;

/// Operators by grid size (nx, ny) for elements dx × dy of one contact modulus.
pub(super) struct OperatorCache {
    dx_m: f64,
    dy_m: f64,
    contact_modulus_pa: f64,
    operators: HashMap<(usize, usize), FftInfluence>,
    plans: FftPlans,
    table: Option<InfluenceTable>,
}

impl OperatorCache {
    /// An empty cache for elements dx × dy (m) and contact modulus E* (Pa).
    pub(super) fn new(dx_m: f64, dy_m: f64, contact_modulus_pa: f64) -> Self {
        Self {
            dx_m,
            dy_m,
            contact_modulus_pa,
            operators: HashMap::new(),
            plans: FftPlans::new(),
            table: None,
        }
    }

    /// The influence coefficients of an nx × ny grid. The shared table grows to hold it
    /// (by a quarter more than needed, so that slowly growing patches do not rebuild it at
    /// every size).
    pub(super) fn table(&mut self, nx: usize, ny: usize) -> InfluenceTable {
        self.full_table(nx, ny).leading(nx, ny)
    }

    /// The shared table, grown (as in [`OperatorCache::table`]) to hold at least nx × ny.
    pub(super) fn full_table(&mut self, nx: usize, ny: usize) -> &InfluenceTable {
        let (tx, ty) = self.table.as_ref().map_or((0, 0), InfluenceTable::size);
        if nx > tx || ny > ty {
            let grow = |n: usize, t: usize| if n > t { n + n / 4 } else { t };
            self.table = Some(InfluenceTable::new(
                grow(nx, tx),
                grow(ny, ty),
                self.dx_m,
                self.dy_m,
                self.contact_modulus_pa,
            ));
        }
        match &self.table {
            Some(t) => t,
            None => unreachable!("the table was just built"),
        }
    }

    /// The operator of an nx × ny grid (the cache is emptied when a new size would take it
    /// beyond [`OPERATOR_CACHE_ELEMENTS`]; plans and coefficients are kept).
    pub(super) fn get(&mut self, size: (usize, usize)) -> &mut FftInfluence {
        if !self.operators.contains_key(&size) {
            let held: usize = self.operators.keys().map(|&(nx, ny)| nx * ny).sum();
            if held + size.0 * size.1 > OPERATOR_CACHE_ELEMENTS {
                self.operators.clear();
            }
            let table = self.table(size.0, size.1);
            let op = FftInfluence::with_plans(&table, &mut self.plans);
            self.operators.insert(size, op);
        }
        match self.operators.get_mut(&size) {
            Some(op) => op,
            None => unreachable!("the operator was just inserted"),
        }
    }
}
