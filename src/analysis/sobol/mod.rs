//! Variance-based (Sobol) sensitivity indices by pick-freeze, generic over
//! the model: what share of a response's variance each input causes, alone
//! (the first-order index S) and with all its interactions (the total
//! index ST).
//!
//! **Inputs and groups.** An input is one or more coordinates of the
//! model's x that vary together (the target position is one input of five
//! coordinates); a group is a set of inputs, and its indices are the closed
//! indices of its inputs taken together: S of a group is
//! Var(E[Y | X_G]) / Var(Y), ST of a group is 1 − Var(E[Y | X_~G]) / Var(Y).
//!
//! **Pick-freeze.** Two independent samples A and B of N points each, and
//! for every input (and every group) the matrix AB whose coordinates are
//! A's except the input's, taken from B ([`Columns`]: one matrix per
//! distinct set, so a group equal to an input or to another group costs
//! nothing more). That is N·(k + 2) evaluations for k inputs, plus N per
//! group. With y = f(A), y′ = f(B) and y_i = f(AB_i) at sample j:
//!
//! * V_i = (1/N) Σ_j (y′_j − ȳ)(y_i,j − y_j) (Saltelli et al. 2010, table 2
//!   row (b), with y′ centred on the mean of A and B);
//! * V_Ti = (1/2N) Σ_j (y_j − y_i,j)² (Jansen 1999; Saltelli et al. 2010,
//!   table 2 row (f));
//! * V = the variance of A's and B's 2N values together;
//! * S_i = V_i / V and ST_i = V_Ti / V.
//!
//! A first-order estimate can be negative when the true index is near 0:
//! it is reported as it is, never clipped, and flagged ([`Sign`]).
//!
//! **Streaming, exact.** The responses are centred and scaled by a pilot
//! (the first chunk of A) and summed per chunk of [`CHUNK`] samples in
//! f64, in a fixed order; each chunk's sums are then added, in fixed point
//! (i128), to the sums of its batch ([`SobolSums`]). Integer sums add
//! exactly in any order, so the result is the same bits whatever the
//! thread count, the cut into blocks or the order blocks finish in; memory
//! is the batches' sums, flat in N.
//!
//! **Uncertainty.** Samples are independent, and chunk c goes to batch
//! c mod [`BATCHES`]: each batch is an independent estimate. The standard
//! uncertainty of a ratio R = X/Y of sums is the spread of the batches'
//! linearised contributions, u²(R) = B/(B − 1) Σ_b (X_b − R·Y_b)² / Y², as
//! the run's batch means do ([`crate::mc::uncertainty`]).
//!
//! `model` holds the model trait and a plain driver for any f(x) (the
//! tests' Ishigami and G functions); the robot's vectorized driver lives in
//! `crate::mc::sobol` and shares the sums and the estimates.

mod indices;
pub mod model;
mod sums;
#[cfg(test)]
mod tests;

pub use indices::{Index, ResponseIndices, Sign, estimate, widest};
pub use model::{Model, estimate_model};
pub use sums::{ChunkSums, Pilot, SobolSums, Z_LIMIT, keeps};

/// Samples per chunk: the unit of the f64 sums and of the batches.
pub const CHUNK: usize = 256;

/// Independent batches of chunks (chunk c in batch c mod 16).
pub const BATCHES: usize = 16;

/// A group of inputs, its indices the closed indices of its members.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Group {
    pub name: String,
    /// Input indices, ascending, no repeats, not empty.
    pub members: Vec<usize>,
}

/// What the indices are of: the inputs by name, then the groups.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Subjects {
    pub inputs: Vec<String>,
    pub groups: Vec<Group>,
}

/// Why a set of subjects is refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SubjectsError {
    #[error("there are no inputs")]
    NoInputs,
    #[error("group `{0}` has no inputs")]
    EmptyGroup(String),
    #[error("group `{group}` names input {member}, of {inputs}")]
    NoSuchMember {
        group: String,
        member: usize,
        inputs: usize,
    },
}

impl Subjects {
    /// The inputs and groups; a group's members are sorted and deduplicated.
    pub fn new(inputs: Vec<String>, groups: Vec<Group>) -> Result<Subjects, SubjectsError> {
        if inputs.is_empty() {
            return Err(SubjectsError::NoInputs);
        }
        let mut out = Vec::with_capacity(groups.len());
        for mut g in groups {
            g.members.sort_unstable();
            g.members.dedup();
            if g.members.is_empty() {
                return Err(SubjectsError::EmptyGroup(g.name));
            }
            if let Some(&m) = g.members.iter().find(|&&m| m >= inputs.len()) {
                return Err(SubjectsError::NoSuchMember {
                    group: g.name,
                    member: m,
                    inputs: inputs.len(),
                });
            }
            out.push(g);
        }
        Ok(Subjects {
            inputs,
            groups: out,
        })
    }

    /// Rows of indices: every input, then every group.
    pub fn rows(&self) -> usize {
        self.inputs.len() + self.groups.len()
    }

    /// The name of row `row`.
    pub fn name(&self, row: usize) -> &str {
        match self.inputs.get(row) {
            Some(n) => n,
            None => &self.groups[row - self.inputs.len()].name,
        }
    }
}

/// The matrices AB beyond A and B: one per distinct set of inputs taken
/// from B, and which one each row of indices reads.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Columns {
    /// The inputs taken from B in each matrix, ascending.
    pub sets: Vec<Vec<usize>>,
    /// The matrix of each row (input, then group).
    pub of_row: Vec<usize>,
    /// Rows that are inputs (the first `inputs` rows).
    pub inputs: usize,
}

impl Columns {
    pub fn new(subjects: &Subjects) -> Columns {
        let mut sets: Vec<Vec<usize>> = Vec::new();
        let mut of_row = Vec::with_capacity(subjects.rows());
        let mut place = |set: Vec<usize>| match sets.iter().position(|s| *s == set) {
            Some(c) => c,
            None => {
                sets.push(set);
                sets.len() - 1
            }
        };
        for i in 0..subjects.inputs.len() {
            of_row.push(place(vec![i]));
        }
        for g in &subjects.groups {
            of_row.push(place(g.members.clone()));
        }
        Columns {
            sets,
            of_row,
            inputs: subjects.inputs.len(),
        }
    }

    pub fn len(&self) -> usize {
        self.sets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }

    /// Model evaluations per sample: A, B and every matrix AB.
    pub fn evaluations_per_sample(&self) -> u64 {
        2 + self.sets.len() as u64
    }
}
