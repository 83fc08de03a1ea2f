//! What a block of a run yields, and a round's blocks folded.
//!
//! A block's moments are folded chunk by chunk in a fixed order by its
//! model's kernel, and its histogram counts go to its thread's buffer.
//! The blocks of a round are folded in block order ([`Folded::fold`]), the
//! rounds merged in round order: a Chan merge per slot, so the order is
//! part of the bits, and it depends on the study alone.

use serde::{Deserialize, Serialize};

use crate::mc::StatsTable;
use crate::mc::stats::Moments;
use crate::mc::table::Layout;

/// What a block yields besides its histogram counts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct BlockResult {
    pub rep: usize,
    /// `[config][response]`, folded chunk by chunk.
    pub moments: Vec<Moments>,
    /// Infeasible trials per configuration.
    pub infeasible: Vec<u64>,
    /// Trials evaluated, feasible or not, all configurations.
    pub trials: u64,
}

/// A round's blocks folded in block order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Folded {
    /// `[rep][config][response]`
    pub moments: Vec<Moments>,
    /// Infeasible trials per `[rep][config]`.
    pub infeasible: Vec<u64>,
    /// Trials evaluated, feasible or not, all configurations.
    pub trials: u64,
}

impl Folded {
    /// Nothing folded, for `layout`.
    pub(crate) fn new(layout: Layout) -> Folded {
        Folded {
            moments: vec![Moments::default(); layout.slots()],
            infeasible: vec![0; layout.replicates * layout.configs],
            trials: 0,
        }
    }

    /// Whether this is of `layout`.
    pub(crate) fn has_shape(&self, layout: Layout) -> bool {
        self.moments.len() == layout.slots()
            && self.infeasible.len() == layout.replicates * layout.configs
    }

    /// Whether `res` is a block of `layout`.
    pub(crate) fn fits(layout: Layout, res: &BlockResult) -> bool {
        res.rep < layout.replicates
            && res.moments.len() == layout.configs * layout.responses
            && res.infeasible.len() == layout.configs
    }

    /// Folds the next block in: a Chan merge per slot, so the order is part
    /// of the bits.
    pub(crate) fn fold(&mut self, layout: Layout, res: &BlockResult) {
        let own = Layout {
            replicates: 1,
            ..layout
        };
        for config in 0..layout.configs {
            let slots = layout.slots_of(res.rep, config);
            for (p, m) in self.moments[slots]
                .iter_mut()
                .zip(&res.moments[own.slots_of(0, config)])
            {
                p.merge(m);
            }
            self.infeasible[layout.cell(res.rep, config)] += res.infeasible[config];
        }
        self.trials += res.trials;
    }

    /// Merges the folded round into `table`'s moments and infeasible counts
    /// (rounds are merged in round order: the order is part of the bits).
    pub(crate) fn merge_into(&self, table: &mut StatsTable) {
        for (m, p) in table.moments.iter_mut().zip(&self.moments) {
            m.merge(p);
        }
        for (a, p) in table.infeasible.iter_mut().zip(&self.infeasible) {
            *a += p;
        }
    }
}
