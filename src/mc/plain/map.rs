//! The map block of the plain model: one configuration's trials, each
//! chunk (one target position) accumulated into the cell of its target by
//! the run's own chunk pass.

use crate::mc::cells::{BlockCells, CellCounts, Mapping};
use crate::mc::kernel::{self, Count, Scratch};
use crate::mc::schedule::Block;
use crate::mc::simd::{Isa, Kernel};
use crate::mc::visit::visit;

/// A block of one configuration's trials, each chunk accumulated into the
/// cell of its target.
pub(crate) struct MapBlock<'a, C> {
    pub map: &'a Mapping<'a>,
    pub block: &'a Block,
    pub ranges: &'a [(f64, f64)],
    /// This thread's counts.
    pub counts: &'a mut CellCounts<C>,
    pub scratch: &'a mut Scratch,
    /// Per cell, its entry in this block (`u32::MAX`: none); left all
    /// `u32::MAX` again.
    pub slots: &'a mut [u32],
}

impl<C: Count> Kernel for MapBlock<'_, C> {
    type Output = BlockCells;

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) -> BlockCells {
        let MapBlock {
            map,
            block,
            ranges,
            counts,
            scratch,
            slots,
        } = self;
        let plan = map.plan;
        let mut out = BlockCells::new(map.rows.len());
        visit(
            isa,
            plan,
            block,
            plan.trials_per_cluster,
            map.config..map.config + 1,
            scratch,
            |_, s, n, bad, place| {
                out.trials += n as u64;
                let cell = map.grid.locate(place.target.p_mm);
                let e = out.entry(slots, cell);
                let (counts, batch) = counts.of(cell, place.position);
                let refused = kernel::accumulate_all(
                    isa, s, map.rows, n, bad, e.moments, counts, batch, ranges,
                );
                *e.infeasible += (bad + refused) as u64;
            },
        );
        out.clear(slots);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mc::cells::grid::{Grid, MapSpec};
    use crate::mc::model::Model;
    use crate::mc::plan::{Plain, Plan};
    use crate::mc::simd;

    #[test]
    fn avx2_and_the_baseline_map_a_block_to_the_same_bits() {
        let test = "plain::map::avx2_and_the_baseline_map_a_block_to_the_same_bits";
        let Some(isas) = simd::avx2_against_baseline(test) else {
            return;
        };
        let study = crate::mc::plain::every_path_study();
        let plan = Plan::new(&study);
        let grid = Grid::of(&study, MapSpec::default());
        let shape = Plain.map_rows(&plan);
        let map = Mapping {
            plan: &plan,
            config: 0,
            grid: &grid,
            rows: &shape.rows,
        };
        let ranges = crate::mc::pilot_ranges(&plan)[..shape.rows.len()].to_vec();
        // several positions, so several cells
        let block = Block {
            rep: 0,
            units: 1..12,
        };
        let [baseline, avx2] = isas.map(|isa| {
            let mut counts = CellCounts::<u32>::new(grid.cells(), shape.rows.len());
            let mut scratch = Scratch::new(&plan);
            let mut slots = vec![u32::MAX; grid.cells()];
            let kernel = MapBlock {
                map: &map,
                block: &block,
                ranges: &ranges,
                counts: &mut counts,
                scratch: &mut scratch,
                slots: &mut slots,
            };
            let cells = isa.run(kernel);
            assert!(slots.iter().all(|&s| s == u32::MAX), "slots left clear");
            (cells, counts)
        });
        assert!(baseline.0.cells.len() > 1 && baseline.0.trials > 0);
        assert_eq!(avx2, baseline);
    }
}
