//! ADD's edge checks for a whole batch, with the flights of different
//! samples side by side in lanes (`sim::fly_lanes`).
//!
//! Each sample of a batch takes the first valid of its candidate edges in
//! cost order, then (in the goal region) has its inspection hover checked.
//! One closed-loop flight waits on its own latency; the flights of different
//! samples are independent, so every worker thread flies eight of them
//! together, whichever samples they come from ([`add_batch_in_lanes`]).
//!
//! * A lane that frees takes, in this order: the next flight of a check in
//!   progress; a new check for a sample with none in flight (its hover, or
//!   its next candidate); a later candidate of a sample still waiting for
//!   an earlier one's verdict (speculation into a lane that would idle).
//!   A sample takes the first candidate in order whose verdict is valid
//!   once every earlier one is known invalid, and drops the checks of the
//!   later ones: the parents, the states and the hovers are those of
//!   checking each sample's candidates one after another, whatever the
//!   thread count (only the number of checks run varies, as with the
//!   threads' speculation of [`add_batch_plain`]).
//! * An edge's check is a flight per member, in stages ([`LaneChecks`]):
//!   MP-ARM-RADA flies its nominal member first, then the perturbed member
//!   that last failed, then the rest, each stage once the one before it
//!   completed, and the first failure drops the check's other flights.
//! * Workers take flights from a shared board under a lock (a flight is
//!   hundreds to thousands of steps); a worker that finds nothing to start
//!   while others still fly waits for their results.

use super::edge::EdgeValidator;
use crate::sim::{fly_lanes, LaneFeed, LaneFlight, LaneSim, Outcome, SimState};
use crate::trajectory::{Segment, SegmentRef};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Instant;

/// Lanes per worker (two AVX2 registers).
const LANES: usize = 8;

/// A validator whose check of an edge is one closed-loop flight per member,
/// which can share lanes with other edges' flights.
pub(crate) trait LaneChecks: EdgeValidator {
    /// The closed loop of a member.
    type Sim<'s>: LaneSim
    where
        Self: 's;
    /// Members flown per edge.
    fn members(&self) -> usize;
    /// Member `i`'s closed loop.
    fn sim(&self, i: usize) -> Self::Sim<'_>;
    /// Integration step \[s\].
    fn step(&self) -> f64;
    /// Member `i`'s state in a node's data.
    fn member_state(data: &Self::Data, i: usize) -> SimState;
    /// A node's data from the members' states.
    fn data_of(states: &[SimState]) -> Self::Data;
    /// The members in the order they fly, and where each stage ends (the
    /// last at [`LaneChecks::members`]): a stage's flights start once the
    /// stages before it completed.
    fn stages(&self) -> (Vec<usize>, Vec<usize>);
    /// Member `i` failed a check.
    fn failed(&self, _i: usize) {}
}

/// One sample's checks: its candidate edges in cost order (each leaving a
/// node with the given data), and whether its end gets the inspection hover.
pub(crate) struct BatchJob<'a, D> {
    /// `(parent's data, edge)`, in the order they are tried.
    pub(crate) cands: Vec<(&'a D, Segment)>,
    /// True when the sample lies in the goal region.
    pub(crate) hold: bool,
}

/// What a sample's checks found: its first valid candidate.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Found<D> {
    /// Index of the candidate in the sample's list.
    pub(crate) cand: usize,
    /// The child's data.
    pub(crate) data: D,
    /// The data at the end of its hover, when that was checked and held.
    pub(crate) hold: Option<D>,
    /// When its last check ended \[s since the search started\].
    pub(crate) t_done: f64,
}

/// A sample's result: what it found, or `None` when no candidate is valid.
pub(crate) type BatchResult<D> = Option<Found<D>>;

/// The plain way: each sample's candidates in order (later ones checked
/// speculatively by idle threads), samples in parallel. Same results as
/// [`add_batch_in_lanes`].
pub(crate) fn add_batch_plain<V: EdgeValidator>(
    v: &V,
    jobs: &[BatchJob<'_, V::Data>],
    hold_steps: u64,
    t0: Instant,
    validations: &AtomicU64,
) -> Vec<BatchResult<V::Data>> {
    use rayon::prelude::*;
    jobs.par_iter()
        .map(|job| {
            let (i, d) =
                job.cands
                    .par_iter()
                    .enumerate()
                    .find_map_first(|(i, (parent, seg))| {
                        validations.fetch_add(1, Ordering::Relaxed);
                        v.check_edge(parent, seg).map(|d| (i, d))
                    })?;
            let hold = if job.hold {
                validations.fetch_add(1, Ordering::Relaxed);
                v.check_hold(&d, &job.cands[i].1, hold_steps)
            } else {
                None
            };
            Some(Found {
                cand: i,
                data: d,
                hold,
                t_done: t0.elapsed().as_secs_f64(),
            })
        })
        .collect()
}

/// What is being checked for a sample: a candidate edge, or the hover.
#[derive(Clone, Copy, Debug, PartialEq)]
enum What {
    Edge(usize),
    Hold,
}

/// A check in progress: the members' states (start states, replaced by end
/// states as their flights complete) and which flights started and completed.
struct Run {
    what: What,
    /// Index of the check among the batch's (names its flights).
    serial: usize,
    states: Vec<SimState>,
    /// Segment the flights follow and the step they end at.
    seg: Segment,
    k_end: u64,
    /// Flights started: the first `started` members of the order.
    started: usize,
    /// Flights completed, by member.
    completed: Vec<bool>,
}

impl Run {
    /// End (order position) of the first stage not yet completed.
    fn stage_end(&self, plan: &Plan) -> usize {
        let n = plan.order.len();
        let first_open = plan
            .order
            .iter()
            .position(|&m| !self.completed[m])
            .unwrap_or(n);
        plan.ends
            .iter()
            .copied()
            .find(|&e| e > first_open)
            .unwrap_or(n)
    }
}

/// What is known of a candidate.
enum Verdict<D> {
    Unknown,
    Invalid,
    Valid(D),
}

/// A sample on the board.
struct Slot<D> {
    /// First serial of its candidates (its hover: `first + cands`).
    first: usize,
    /// Next candidate to start.
    next_cand: usize,
    /// Checks in flight, the earliest candidate first.
    runs: Vec<Run>,
    verdicts: Vec<Verdict<D>>,
    /// The valid candidate taken and the child's data.
    found: Option<(usize, D)>,
    /// Hover checked and held: the data at its end.
    held: Option<D>,
    /// Resolved: `found` (and the hover) final, with the time.
    done: Option<f64>,
}

impl<D> Slot<D> {
    /// The first candidate not known invalid, if its verdict is in: the
    /// sample's answer (`Some(None)`: every candidate is invalid).
    fn answer(&mut self) -> Option<Option<(usize, D)>> {
        let c = self
            .verdicts
            .iter()
            .position(|v| !matches!(v, Verdict::Invalid));
        match c {
            None => Some(None),
            Some(c) => match std::mem::replace(&mut self.verdicts[c], Verdict::Unknown) {
                Verdict::Valid(d) => Some(Some((c, d))),
                other => {
                    self.verdicts[c] = other;
                    None
                }
            },
        }
    }
}

/// The shared board: every sample's state and the workers' count.
struct Board<D> {
    slots: Vec<Slot<D>>,
    open: usize,
    /// Workers inside `fly_lanes`.
    flying: usize,
}

/// The members' order and stage ends (the same for every check of a batch).
struct Plan {
    order: Vec<usize>,
    ends: Vec<usize>,
}

struct Shared<'a, 'j, V: LaneChecks> {
    v: &'a V,
    jobs: &'a [BatchJob<'j, V::Data>],
    plan: Plan,
    hold_steps: u64,
    t0: Instant,
    validations: &'a AtomicU64,
    board: Mutex<Board<V::Data>>,
    /// Per check (serial), whether its flights are still wanted: readable
    /// without the lock (`LaneFeed::wanted`).
    wanted: Vec<AtomicBool>,
    wake: Condvar,
}

/// A flight's tag: the slot, the member and the check's serial.
fn tag(slot: usize, member: usize, serial: usize) -> usize {
    slot | (member << 16) | (serial << 32)
}

fn untag(t: usize) -> (usize, usize, usize) {
    (t & 0xffff, (t >> 16) & 0xffff, t >> 32)
}

/// What a free lane takes: the next flight of slot `i`'s `j`-th check in
/// progress, or a new check of slot `i`.
enum Choice {
    Next(usize, usize),
    Check(usize),
}

/// A flight to start.
struct FlightStart {
    /// The sample's slot.
    slot: usize,
    /// The member flown.
    member: usize,
    /// The check's serial.
    serial: usize,
    /// Where it starts.
    state: SimState,
    /// The segment it follows and the step it ends at.
    seg: Segment,
    k_end: u64,
}

impl<V: LaneChecks> Shared<'_, '_, V> {
    /// What to start next, if anything (see [`Shared::take`]).
    fn choose(&self, b: &Board<V::Data>) -> Option<Choice> {
        for (i, s) in b.slots.iter().enumerate() {
            for (j, r) in s.runs.iter().enumerate() {
                if r.started < r.stage_end(&self.plan) {
                    return Some(Choice::Next(i, j));
                }
            }
        }
        if let Some(i) = b
            .slots
            .iter()
            .position(|s| s.done.is_none() && s.runs.is_empty())
        {
            return Some(Choice::Check(i));
        }
        (0..b.slots.len())
            .filter(|&i| {
                let s = &b.slots[i];
                s.done.is_none() && s.found.is_none() && s.next_cand < s.verdicts.len()
            })
            .min_by_key(|&i| (b.slots[i].runs.len(), i))
            .map(Choice::Check)
    }

    /// The next flight to start, if any (under the lock): first the
    /// unstarted flights of checks in progress in their first stage not yet
    /// completed; then a new check for a sample with none in flight (its
    /// hover, or its next candidate); then, into lanes that would otherwise
    /// idle (speculation), a later candidate of a sample still waiting for
    /// an earlier one's verdict.
    fn take(&self, b: &mut Board<V::Data>) -> Option<FlightStart> {
        match self.choose(b)? {
            Choice::Next(i, j) => {
                let r = &mut b.slots[i].runs[j];
                let m = self.plan.order[r.started];
                r.started += 1;
                Some(FlightStart {
                    slot: i,
                    member: m,
                    serial: r.serial,
                    state: r.states[m],
                    seg: r.seg,
                    k_end: r.k_end,
                })
            }
            Choice::Check(i) => Some(self.new_check(b, i)),
        }
    }

    /// Starts slot `i`'s next check (its hover once its edge is found, else
    /// its next candidate) with the first member's flight.
    fn new_check(&self, b: &mut Board<V::Data>, i: usize) -> FlightStart {
        let s = &mut b.slots[i];
        let job = &self.jobs[i];
        let (what, serial, from, seg, k_end) = match &s.found {
            Some((c, d)) => {
                let k = V::member_state(d, 0).k;
                let serial = s.first + job.cands.len();
                (What::Hold, serial, d, job.cands[*c].1, k + self.hold_steps)
            }
            None => {
                let c = s.next_cand;
                s.next_cand += 1;
                let (parent, seg) = &job.cands[c];
                (What::Edge(c), s.first + c, *parent, *seg, seg.k_end())
            }
        };
        self.validations.fetch_add(1, Ordering::Relaxed);
        let states: Vec<SimState> = (0..self.v.members())
            .map(|m| V::member_state(from, m))
            .collect();
        let m = self.plan.order[0];
        let st = states[m];
        s.runs.push(Run {
            what,
            serial,
            states,
            seg,
            k_end,
            started: 1,
            completed: vec![false; self.plan.order.len()],
        });
        FlightStart {
            slot: i,
            member: m,
            serial,
            state: st,
            seg,
            k_end,
        }
    }

    /// True when some flight could start now (under the lock).
    fn startable(&self, b: &Board<V::Data>) -> bool {
        self.choose(b).is_some()
    }

    /// Drops check `serial`'s flights still in the lanes.
    fn drop_run(&self, serial: usize) {
        self.wanted[serial].store(false, Ordering::Relaxed);
    }

    /// A flight of slot `i` ended (under the lock).
    fn ended(&self, b: &mut Board<V::Data>, t: usize, outcome: &Outcome, state: &SimState) {
        let (i, m, serial) = untag(t);
        let s = &mut b.slots[i];
        let Some(at) = s.runs.iter().position(|r| r.serial == serial) else {
            return; // its check was dropped
        };
        let r = &mut s.runs[at];
        let verdict = if outcome.is_completed() {
            r.states[m] = *state;
            r.completed[m] = true;
            if !r.completed.iter().all(|&c| c) {
                return;
            }
            Verdict::Valid(V::data_of(&r.states))
        } else {
            self.v.failed(m);
            Verdict::Invalid
        };
        let r = s.runs.remove(at);
        self.drop_run(r.serial);
        let resolved = match r.what {
            What::Hold => {
                if let Verdict::Valid(d) = verdict {
                    s.held = Some(d);
                }
                true
            }
            What::Edge(c) => {
                s.verdicts[c] = verdict;
                match s.answer() {
                    None => false,
                    Some(answer) => {
                        // Later candidates' checks are not needed.
                        for r in s.runs.drain(..) {
                            self.drop_run(r.serial);
                        }
                        let hold = answer.is_some() && self.jobs[i].hold;
                        s.found = answer;
                        !hold
                    }
                }
            }
        };
        if resolved {
            s.done = Some(self.t0.elapsed().as_secs_f64());
            b.open -= 1;
        }
    }
}

/// A worker's feed: flights from the board, ends back to it.
struct Feed<'s, 'a, 'j, V: LaneChecks> {
    shared: &'s Shared<'a, 'j, V>,
}

impl<'s, V: LaneChecks> LaneFeed<V::Sim<'s>, SegmentRef> for Feed<'s, '_, '_, V> {
    fn next(&mut self) -> Option<LaneFlight<V::Sim<'s>, SegmentRef>> {
        let sh = self.shared;
        let mut b = sh.board.lock().expect("board lock");
        let f = sh.take(&mut b)?;
        Some(LaneFlight {
            sim: sh.v.sim(f.member),
            state: f.state,
            reference: SegmentRef {
                seg: f.seg,
                dt: sh.v.step(),
            },
            k_end: f.k_end,
            tag: tag(f.slot, f.member, f.serial),
        })
    }

    fn done(&mut self, t: usize, outcome: Outcome, state: &SimState) -> bool {
        let sh = self.shared;
        let mut b = sh.board.lock().expect("board lock");
        sh.ended(&mut b, t, &outcome, state);
        drop(b);
        sh.wake.notify_all();
        true
    }

    #[inline(always)]
    fn wanted(&self, t: usize) -> bool {
        self.shared.wanted[untag(t).2].load(Ordering::Relaxed)
    }
}

/// ADD's checks for a batch in lanes (see the module doc): per sample, the
/// first valid candidate and, in the goal region, its hover; the results of
/// checking each sample's candidates in order, whatever the thread count.
pub(crate) fn add_batch_in_lanes<V: LaneChecks>(
    v: &V,
    jobs: &[BatchJob<'_, V::Data>],
    hold_steps: u64,
    t0: Instant,
    validations: &AtomicU64,
) -> Vec<BatchResult<V::Data>> {
    if jobs.len() > 0xffff || v.members() > 0xffff || usize::BITS < 64 {
        return add_batch_plain(v, jobs, hold_steps, t0, validations);
    }
    let (order, ends) = v.stages();
    debug_assert_eq!(ends.last().copied(), Some(v.members()));
    let mut open = 0;
    let mut serials = 0;
    let slots = jobs
        .iter()
        .map(|j| {
            let empty = j.cands.is_empty();
            open += usize::from(!empty);
            let first = serials;
            serials += j.cands.len() + 1;
            Slot {
                first,
                next_cand: 0,
                runs: Vec::new(),
                verdicts: j.cands.iter().map(|_| Verdict::Unknown).collect(),
                found: None,
                held: None,
                done: empty.then(|| t0.elapsed().as_secs_f64()),
            }
        })
        .collect();
    let shared = Shared {
        v,
        jobs,
        plan: Plan { order, ends },
        hold_steps,
        t0,
        validations,
        board: Mutex::new(Board {
            slots,
            open,
            flying: 0,
        }),
        wanted: (0..serials).map(|_| AtomicBool::new(true)).collect(),
        wake: Condvar::new(),
    };
    let worker = || loop {
        {
            let mut b = shared.board.lock().expect("board lock");
            if b.open == 0 {
                return;
            }
            b.flying += 1;
        }
        fly_lanes::<LANES, _, _, _>(&mut Feed { shared: &shared });
        let mut b = shared.board.lock().expect("board lock");
        b.flying -= 1;
        shared.wake.notify_all();
        // Nothing to start: wait while others fly (their ends may open new checks).
        while b.open > 0 && b.flying > 0 && !shared.startable(&b) {
            b = shared.wake.wait(b).expect("board lock");
        }
        if b.open == 0 || !shared.startable(&b) {
            debug_assert_eq!(b.open, 0, "an open sample with nothing to fly");
            return;
        }
    };
    let workers = rayon::current_num_threads().min(jobs.len()).max(1);
    rayon::scope(|s| {
        for _ in 1..workers {
            s.spawn(|_| worker());
        }
        worker();
    });
    let board = shared.board.into_inner().expect("board lock");
    board
        .slots
        .into_iter()
        .map(|s| {
            let (cand, data) = s.found?;
            Some(Found {
                cand,
                data,
                hold: s.held,
                t_done: s.done.unwrap_or(f64::NAN),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::edge::ClosedLoop;
    use crate::scenario::Scenario;
    use crate::uncertainty::{ensemble_worlds, Ensemble};
    use crate::world::World;

    fn bridge() -> World {
        let scn = Scenario::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/bridge.toml"
        ))
        .unwrap();
        World::new(&scn).unwrap()
    }

    /// A batch to check.
    struct Fixture<D> {
        /// The parents' data.
        parents: Vec<D>,
        /// Candidates `(parent, edge)`.
        cands: Vec<(usize, Segment)>,
        /// Samples: lists of candidates.
        samples: Vec<Vec<usize>>,
    }

    /// Parents: the start and states reached from it by short edges; and a
    /// batch of samples whose candidates run from clear edges to edges into
    /// the deck, some samples with every candidate invalid, some with none,
    /// some in the goal region (a hover after their edge).
    fn batch_of<V: EdgeValidator>(v: &V, world: &World, root: V::Data) -> Fixture<V::Data> {
        let start = world.start.config();
        let mut parents = vec![(root.clone(), start)];
        for (i, d) in [[0.3, 0.4, -0.3], [-0.4, 0.3, -0.6], [0.6, 0.5, 0.2]]
            .into_iter()
            .enumerate()
        {
            let seg = Segment {
                k0: 0,
                n: 1200 + 150 * i as u64,
                from: start,
                delta: d,
            };
            let data = v.check_edge(&root, &seg).expect("a clear first edge");
            let to = [start[0] + d[0], start[1] + d[1], start[2] + d[2]];
            parents.push((data, to));
        }
        let mut cands = Vec::new();
        for t in 0..40u64 {
            let (p, from) = (
                t as usize % parents.len(),
                parents[t as usize % parents.len()].1,
            );
            // Down towards the deck (z = 9) by 0.1 .. 2.0 m, across, turning.
            let dz = -0.1 - 0.048 * t as f64;
            let dx = 0.6 * ((t as f64) * 0.7).sin();
            let seg = Segment {
                k0: if p == 0 {
                    0
                } else {
                    1200 + 150 * (p as u64 - 1)
                },
                n: 500 + 37 * t,
                from,
                delta: [dx, dz, 0.5 * ((t as f64) * 1.3).cos()],
            };
            cands.push((p, seg));
        }
        // Samples: runs of the candidate list, one empty.
        // Samples: lists of candidates (the first few to 13 are mostly
        // valid, the rest go too deep), one empty.
        let groups = vec![
            vec![4, 8, 12, 13, 0],
            vec![14, 15, 16],
            vec![],
            vec![0, 1],
            (16..28).rev().collect(),
            vec![12, 9, 10],
            (28..40).collect(),
            vec![4, 5],
            vec![2],
            vec![3, 30, 1],
        ];
        Fixture {
            parents: parents.into_iter().map(|p| p.0).collect(),
            cands,
            samples: groups,
        }
    }

    fn same_in_lanes_and_plain<V: EdgeValidator + LaneChecks>(v: &V, world: &World, root: V::Data)
    where
        V::Data: PartialEq,
    {
        let Fixture {
            parents,
            cands,
            samples: groups,
        } = batch_of(v, world, root);
        let jobs: Vec<BatchJob<'_, V::Data>> = groups
            .iter()
            .enumerate()
            .map(|(j, g)| BatchJob {
                cands: g
                    .iter()
                    .map(|&c| (&parents[cands[c].0], cands[c].1))
                    .collect(),
                hold: j % 3 != 1,
            })
            .collect();
        let t0 = Instant::now();
        let n = AtomicU64::new(0);
        let strip = |r: Vec<BatchResult<V::Data>>| -> Vec<_> {
            r.into_iter()
                .map(|x| x.map(|f| (f.cand, f.data, f.hold)))
                .collect()
        };
        let want = strip(add_batch_plain(v, &jobs, 700, t0, &n));
        let found = want.iter().filter(|w| w.is_some()).count();
        let held = want
            .iter()
            .filter(|w| w.as_ref().is_some_and(|w| w.2.is_some()))
            .count();
        assert!(
            found >= 3 && found < jobs.len() - 1,
            "{found} samples found a parent"
        );
        assert!(held >= 1, "a hover held");
        assert!(
            want.iter().any(|w| w.as_ref().is_some_and(|w| w.0 > 0)),
            "a sample whose first candidate is invalid"
        );
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let got = strip(pool.install(|| add_batch_in_lanes(v, &jobs, 700, t0, &n)));
            assert!(
                got == want,
                "{threads} threads: lanes differ from one check after another"
            );
        }
    }

    /// MP-ARM-ADA's checks of a batch in lanes: the parent, the child's
    /// state and the hover of each sample are those of checking its
    /// candidates one after another, on 1 and 3 threads.
    #[test]
    fn closed_loop_batch_in_lanes_is_the_batch_checked_in_order() {
        let world = bridge();
        let v = ClosedLoop {
            sim: world.simulator(&world.tau).unwrap(),
        };
        same_in_lanes_and_plain(&v, &world, world.start_state());
    }

    /// The same for MP-ARM-RADA's ensemble (nominal and eight perturbed
    /// members in stages), whichever member it flies alone first.
    #[test]
    fn ensemble_batch_in_lanes_is_the_batch_checked_in_order() {
        let world = bridge();
        let worlds = ensemble_worlds(&world, 1, 8, 4);
        let members_scene = world.scene.tightened(0.05);
        let v = Ensemble::new(
            world.simulator(&world.tau).unwrap(),
            &worlds,
            &members_scene,
        );
        for suspect in [0, 5] {
            v.set_suspect(suspect);
            same_in_lanes_and_plain(&v, &world, v.root(&world));
        }
    }
}
