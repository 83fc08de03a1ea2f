//! The executor's window over a job's blocks (see [`crate::mc::executor`]):
//! which blocks may start (at most two rounds, the second only after the
//! first is merged, at most so many results outstanding) and which results
//! fold next, in block order.
//!
//! A block is started by taking its [`Ticket`], its place in the fold
//! order; its result comes back with the ticket. A ticket is made only
//! here and used up by [`Window::arrived`], so a result cannot come twice,
//! and within one window every result has a place: the slot of a ticket
//! is made when it is issued and emptied only by folding the result it
//! waits for. A ticket of another window is refused ([`Unplaced`]), never
//! dropped: the fold loop would wait for it for ever.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::mc::schedule::Block;

/// Tells windows apart.
static WINDOWS: AtomicU64 = AtomicU64::new(0);

/// A started block's place in the fold order.
#[must_use = "a ticket's block result must come back to its window"]
#[derive(Debug)]
pub(crate) struct Ticket {
    window: u64,
    seq: usize,
}

/// A result its window cannot place: its ticket is another window's.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct Unplaced;

/// The blocks of every round in fold order, and the fold loop's place in
/// them: which blocks have started and which are folded.
pub(crate) struct Window<'b, T> {
    id: u64,
    blocks: &'b [Vec<Block>],
    /// Blocks started and not yet folded, at most.
    most: usize,
    /// The next block to start, as (round, block of the round).
    start: (usize, usize),
    /// The next block to fold.
    fold: (usize, usize),
    /// Blocks folded so far, all rounds.
    folded: usize,
    /// Results of the blocks started and not yet folded, in fold order
    /// (numbers `folded..`); `None` until in.
    results: VecDeque<Option<T>>,
}

impl<'b, T> Window<'b, T> {
    pub(crate) fn new(blocks: &'b [Vec<Block>], most: usize) -> Window<'b, T> {
        Window {
            id: WINDOWS.fetch_add(1, Ordering::Relaxed),
            blocks,
            most: most.max(1),
            start: past_empty(blocks, (0, 0)),
            fold: (0, 0),
            folded: 0,
            results: VecDeque::new(),
        }
    }

    /// Starts the next block, if the window allows it now: round k + 2
    /// only after round k is merged (two sets of buffers), the second round
    /// only after the first is (so the first snapshot does not wait on a
    /// block of the second), and at most `most` results outstanding.
    /// Returns its ticket, its round and the block.
    pub(crate) fn start(&mut self) -> Option<(Ticket, usize, &'b Block)> {
        let (round, i) = self.start;
        let ahead = usize::from(self.fold.0 > 0);
        if self.results.len() >= self.most || round > self.fold.0 + ahead {
            return None;
        }
        let block = self.blocks.get(round)?.get(i)?;
        let ticket = Ticket {
            window: self.id,
            seq: self.folded + self.results.len(),
        };
        self.start = past_empty(self.blocks, (round, i + 1));
        self.results.push_back(None);
        Some((ticket, round, block))
    }

    /// Takes in the result of the block of `ticket`.
    pub(crate) fn arrived(&mut self, ticket: Ticket, result: T) -> Result<(), Unplaced> {
        if ticket.window != self.id {
            return Err(Unplaced);
        }
        let slot = ticket
            .seq
            .checked_sub(self.folded)
            .and_then(|i| self.results.get_mut(i))
            .filter(|slot| slot.is_none())
            .ok_or(Unplaced)?;
        *slot = Some(result);
        Ok(())
    }

    /// The next result in fold order, with its index in its round, if it is
    /// in and of the round being folded.
    pub(crate) fn next_folded(&mut self) -> Option<(usize, T)> {
        let (round, i) = self.fold;
        if i >= self.blocks.get(round)?.len() {
            return None;
        }
        let res = self.results.front_mut()?.take()?;
        self.results.pop_front();
        self.fold.1 += 1;
        self.folded += 1;
        Some((i, res))
    }

    /// The round being folded.
    pub(crate) fn folding(&self) -> usize {
        self.fold.0
    }

    /// The round being folded, if every block of it is.
    pub(crate) fn round_folded(&self) -> Option<usize> {
        let (round, i) = self.fold;
        (i == self.blocks.get(round)?.len()).then_some(round)
    }

    /// After the round being folded is merged.
    pub(crate) fn next_round(&mut self) {
        self.fold = (self.fold.0 + 1, 0);
    }

    /// Every round merged.
    pub(crate) fn done(&self) -> bool {
        self.fold.0 >= self.blocks.len()
    }
}

/// `at`, or the first block after it if it is past the end of its round.
fn past_empty(blocks: &[Vec<Block>], (mut round, mut i): (usize, usize)) -> (usize, usize) {
    while blocks.get(round).is_some_and(|b| i >= b.len()) {
        (round, i) = (round + 1, 0);
    }
    (round, i)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Starts what the window allows: the tickets, and (number, round) of
    /// each.
    fn start_all(w: &mut Window<u64>) -> (Vec<Ticket>, Vec<(usize, usize)>) {
        let mut tickets = Vec::new();
        let mut out = Vec::new();
        while let Some((ticket, round, _)) = w.start() {
            out.push((ticket.seq, round));
            tickets.push(ticket);
        }
        (tickets, out)
    }

    /// Delivers the tickets' results (each its number) in `order`.
    fn arrive(w: &mut Window<u64>, tickets: Vec<Ticket>, order: &[usize]) {
        let mut tickets: Vec<Option<Ticket>> = tickets.into_iter().map(Some).collect();
        for &k in order {
            let t = tickets[k].take().unwrap();
            let seq = t.seq as u64;
            assert_eq!(w.arrived(t, seq), Ok(()));
        }
    }

    fn round(n: u64) -> Vec<Block> {
        (0..n)
            .map(|u| Block {
                rep: 0,
                units: u..u + 1,
            })
            .collect()
    }

    #[test]
    fn the_window_starts_two_rounds_at_most_and_folds_in_block_order() {
        let blocks = vec![round(2), round(3), Vec::new(), round(3), round(2)];
        let mut w = Window::new(&blocks, 4);
        // the first round alone
        let (tickets, started) = start_all(&mut w);
        assert_eq!(started, [(0, 0), (1, 0)]);
        let mut tickets = tickets.into_iter();
        let (first, second) = (tickets.next().unwrap(), tickets.next().unwrap());
        assert_eq!(w.arrived(second, 1), Ok(()));
        assert!(w.next_folded().is_none(), "block 1 waits for block 0");
        assert_eq!(w.arrived(first, 0), Ok(()));
        let folded: Vec<(usize, u64)> = std::iter::from_fn(|| w.next_folded()).collect();
        assert_eq!(folded, [(0, 0), (1, 1)]);
        assert_eq!(w.round_folded(), Some(0));
        w.next_round();
        // rounds 1 and 2 (empty) may run, round 3 only after round 1 is merged;
        // at most four results outstanding
        let (tickets, started) = start_all(&mut w);
        assert_eq!(started, [(2, 1), (3, 1), (4, 1)]);
        arrive(&mut w, tickets, &[2, 0, 1]);
        let folded: Vec<(usize, u64)> = std::iter::from_fn(|| w.next_folded()).collect();
        assert_eq!(folded, [(0, 2), (1, 3), (2, 4)], "indices in the round");
        assert_eq!(w.round_folded(), Some(1));
        w.next_round();
        assert_eq!(
            w.round_folded(),
            Some(2),
            "an empty round is folded at once"
        );
        w.next_round();
        assert_eq!(w.folding(), 3);
        let (_, started) = start_all(&mut w);
        assert_eq!(started, [(5, 3), (6, 3), (7, 3), (8, 4)]);
        assert!(!w.done());
    }

    #[test]
    fn a_result_the_window_cannot_place_is_refused_not_dropped() {
        let blocks = vec![round(2)];
        let mut mine: Window<u64> = Window::new(&blocks, 4);
        let mut other: Window<u64> = Window::new(&blocks, 4);
        let (foreign, _, _) = other.start().unwrap();
        let (own, _, _) = mine.start().unwrap();
        // another window's ticket, even with a number this one has issued
        assert_eq!(foreign.seq, own.seq);
        assert_eq!(mine.arrived(foreign, 9), Err(Unplaced));
        assert!(mine.next_folded().is_none());
        assert_eq!(mine.arrived(own, 0), Ok(()));
        assert_eq!(mine.next_folded(), Some((0, 0)));
    }
}
