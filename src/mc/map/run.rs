//! The map run: the rounds and blocks of a run, one configuration's
//! trials, each into the cell of its target, as a [`Job`] of the executor.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::{Grid, MapError, MapSpec, WorkspaceMap, wide};
use crate::mc::RunState;
use crate::mc::cells::{BlockCells, CellBuffers, CellsFolded, Mapping};
use crate::mc::counts::{CountWidth, lock};
use crate::mc::engine::Engine;
use crate::mc::executor::{Ended, Flow, Job, execute};
use crate::mc::model::{Model, WithModel};
use crate::mc::plan::Plan;
use crate::mc::schedule::{Block, Cut};
use crate::mc::stats::Moments;
use crate::mc::table::Layout;
use crate::study::Study;

impl Engine {
    /// The map of configuration `config` of `study`, cut by `spec`:
    /// `publish` gets it after every round. Stops between blocks when
    /// `cancel` is set; the result is then the last published map, state
    /// `Cancelled`.
    pub fn map(
        &self,
        study: &Study,
        config: usize,
        spec: MapSpec,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&WorkspaceMap) + Send),
    ) -> Result<WorkspaceMap, MapError> {
        study.validate()?;
        spec.validate()?;
        let configs = study.configurations();
        if config >= configs {
            return Err(MapError::NoSuchConfig { config, configs });
        }
        let plan = Plan::new(study);
        plan.with_model(MapRun {
            engine: self,
            config,
            grid: Grid::of(study, spec),
            cancel,
            publish,
            start: Instant::now(),
        })
    }
}

/// A map run, for [`Plan::with_model`].
struct MapRun<'a> {
    engine: &'a Engine,
    config: usize,
    grid: Grid,
    cancel: &'a AtomicBool,
    publish: &'a mut (dyn FnMut(&WorkspaceMap) + Send),
    start: Instant,
}

impl WithModel for MapRun<'_> {
    type Output = Result<WorkspaceMap, MapError>;

    fn run<M: Model>(self, plan: &Plan, model: &M) -> Self::Output {
        let MapRun {
            engine,
            config,
            grid,
            cancel,
            publish,
            start,
        } = self;
        let Cut { rounds, blocks } = Cut::of(plan);
        let shape = model.map_rows(plan);
        let width = CountWidth::of(&rounds, plan.trials_per_cluster);
        let threads = engine.threads();
        let rows = shape.rows.len();
        let buffers = [(); 2].map(|()| CellBuffers::new(width, threads, grid.cells(), rows));
        let map = WorkspaceMap::empty(plan, config, grid, &shape, blocks.len(), threads);
        let mut state = MapState {
            map,
            start,
            publish,
        };
        let layout = Layout {
            replicates: plan.replicates as usize,
            configs: plan.configs,
            responses: plan.rows(),
        };
        let pool = engine.pool();
        let Some(ranges) = pool.install(|| model.pilot(plan, threads, cancel)) else {
            return Ok(state.finish());
        };
        state.map.ranges = ranges[layout.ranges_of(config)][..rows].to_vec();
        let ranges = state.map.ranges.clone();
        let job = MapJob {
            model,
            mapping: Mapping {
                plan,
                config,
                grid: &grid,
                rows: &shape.rows,
            },
            ranges: &ranges,
            buffers: &buffers,
        };
        match execute(pool, &job, &mut state, &blocks, cancel)? {
            Ended::Done | Ended::Stopped => {
                state.map.state = RunState::Done;
                Ok(wide::into_shown(state.map))
            }
            Ended::Cancelled => Ok(state.finish()),
        }
    }
}

/// What the map job's merges build.
struct MapState<'a> {
    map: WorkspaceMap,
    start: Instant,
    publish: &'a mut (dyn FnMut(&WorkspaceMap) + Send),
}

impl MapState<'_> {
    /// The map as it is, `Cancelled`, published once more.
    fn finish(mut self) -> WorkspaceMap {
        self.map.state = RunState::Cancelled;
        self.map.elapsed = self.start.elapsed();
        let map = wide::into_shown(self.map);
        (self.publish)(&map);
        map
    }
}

/// The blocks of a map run.
struct MapJob<'a, M> {
    model: &'a M,
    mapping: Mapping<'a>,
    /// The map's rows' ranges.
    ranges: &'a [(f64, f64)],
    /// Round k counts into set k mod 2.
    buffers: &'a [CellBuffers; 2],
}

impl<'a, M: Model> Job for MapJob<'a, M> {
    /// The model's scratch, and per cell its entry in the block.
    type Scratch = (M::Scratch, Vec<u32>);
    type Output = BlockCells;
    type Round = CellsFolded;
    type State = MapState<'a>;
    type Error = MapError;

    fn scratch(&self) -> Self::Scratch {
        let cells = self.mapping.grid.cells();
        (self.model.scratch(self.mapping.plan), vec![u32::MAX; cells])
    }

    fn output_bytes(&self) -> usize {
        let rows = self.mapping.rows.len();
        self.mapping.grid.cells() * (rows * std::mem::size_of::<Moments>() + 16)
    }

    fn run(&self, scratch: &mut Self::Scratch, round: usize, block: &Block) -> BlockCells {
        let (scratch, slots) = scratch;
        let (map, ranges) = (&self.mapping, self.ranges);
        // one buffer per pool thread: never contended
        let me = rayon::current_thread_index().unwrap_or(0);
        match &self.buffers[round % 2] {
            CellBuffers::Narrow(b) => {
                let mut counts = lock(&b[me % b.len()]);
                self.model
                    .map_block(map, block, ranges, &mut counts, scratch, slots)
            }
            CellBuffers::Wide(b) => {
                let mut counts = lock(&b[me % b.len()]);
                self.model
                    .map_block(map, block, ranges, &mut counts, scratch, slots)
            }
        }
    }

    fn round(&self, _: usize) -> CellsFolded {
        CellsFolded::new(self.mapping.grid.cells(), self.mapping.rows.len())
    }

    fn fold(&self, round: &mut CellsFolded, _: usize, output: BlockCells) {
        round.fold(self.mapping.rows.len(), &output);
    }

    fn merge(
        &self,
        state: &mut MapState<'a>,
        round: usize,
        folded: CellsFolded,
    ) -> Result<Flow, MapError> {
        let map = &mut state.map;
        for (m, p) in map.moments.iter_mut().zip(&folded.moments) {
            m.merge(p);
        }
        for (a, p) in map.infeasible.iter_mut().zip(&folded.infeasible) {
            *a += p;
        }
        self.buffers[round % 2].drain(&mut map.counts, &mut map.batches);
        map.trials_done += folded.trials;
        map.round = round + 1;
        map.state = if round + 1 == map.rounds {
            RunState::Done
        } else {
            RunState::Running
        };
        map.elapsed = state.start.elapsed();
        Ok(Flow::Go)
    }

    fn publish(&self, state: &mut MapState<'a>, _: usize) {
        (state.publish)(&wide::shown(&state.map));
    }
}
