//! One run: the shared state is set up, the chosen engine collapses, the escalation ladder
//! relaxes one rule after another while the run is short of its target ([`crate::Stage`]), and
//! the state is assembled into the output.

use curvlod_mesh::{Mesh, Progress};

use crate::greedy::Greedy;
use crate::passes::Passes;
use crate::state::State;
use crate::validity::Scratch;
use crate::{DecimateError, Engine, Relaxation, Simplified, SimplifyOptions, Stage};

/// Simplifies `mesh` with the engine `options.engine` asks for.
pub(crate) fn run(
    mesh: &Mesh,
    options: &SimplifyOptions,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Simplified, DecimateError> {
    let input_triangles = mesh.triangle_count();
    let target = crate::target_triangles(options.target, input_triangles);
    let total = input_triangles.saturating_sub(target) as u64;
    let mut report = |triangles: usize| {
        progress(Progress::new(
            "simplify",
            input_triangles.saturating_sub(triangles) as u64,
            total,
        ))
    };
    let stages = options.stages();
    let (st, mut s) = descend(mesh, options, &stages, target, &mut report);
    report(st.live);
    let blocked = if st.reached() {
        crate::Refusals::default()
    } else {
        st.census(&mut s)
    };
    st.finish(blocked)
}

/// The engine's collapses until the target, the error bound or the candidates run out.
fn collapse(st: &mut State, s: &mut Scratch, engine: Engine, report: &mut dyn FnMut(usize)) {
    match engine {
        Engine::Greedy => Greedy::new(st).run(st, s, report),
        Engine::Passes => Passes::new(st).run(st, s, report),
    }
}

/// While a stage bounded by the level's error ([`Stage::Holes`], [`Stage::Turn`]) makes
/// progress and the run is short of its target: the collapses since the stage began raised the
/// level's error, so the stage's bound (`bound` picks it out of the state) rises to it and the
/// engine runs again. `progress` counts what the stage did (holes closed, collapses made).
fn raise_bound_while_progress(
    st: &mut State,
    s: &mut Scratch,
    engine: Engine,
    report: &mut dyn FnMut(usize),
    bound: for<'a> fn(&'a mut State<'_>) -> &'a mut Option<f64>,
    progress: fn(&State) -> usize,
) {
    while !st.reached() {
        let level = st.prune_bound();
        if bound(st).is_some_and(|b| b >= level) {
            break;
        }
        *bound(st) = Some(level);
        let before = progress(st);
        collapse(st, s, engine, report);
        if progress(st) == before {
            break;
        }
    }
}

/// [`State::hole_bound_sq`], for [`raise_bound_while_progress`].
fn hole_bound<'a>(st: &'a mut State<'_>) -> &'a mut Option<f64> {
    &mut st.hole_bound_sq
}

/// [`State::turn_bound_sq`], for [`raise_bound_while_progress`].
fn turn_bound<'a>(st: &'a mut State<'_>) -> &'a mut Option<f64> {
    &mut st.turn_bound_sq
}

/// Under [`Stage::Swap`], while the run is short of its target: a round of swaps, each group
/// with the collapse it lets through, then the engine's collapses again (the swaps changed the
/// connectivity, so collapses refused before may pass). Every round that goes on collapsed
/// something, so the rounds end. Whether any swap was made.
fn swap_while_progress(
    st: &mut State,
    s: &mut Scratch,
    engine: Engine,
    report: &mut dyn FnMut(usize),
) -> bool {
    let collapses = st.collapses;
    while !st.reached() && st.swap_round(s) > 0 {
        collapse(st, s, engine, report);
    }
    st.collapses != collapses
}

/// While collapses along non-manifold curves happen and the run is short of its target: such
/// a collapse can leave the vertices around it manifold (their kinds are classified again),
/// and the engine's next run costs their edges from the start.
fn collapse_while_freed(
    st: &mut State,
    s: &mut Scratch,
    engine: Engine,
    report: &mut dyn FnMut(usize),
) {
    while !st.reached() && st.curve_collapses > 0 {
        let (collapses, along) = (st.collapses, st.curve_collapses);
        collapse(st, s, engine, report);
        if st.collapses == collapses || st.curve_collapses == along {
            break;
        }
    }
}

/// Under [`Stage::Bubbles`], while the run is short of its target: the bubbles within the
/// level's error go ([`State::remove_bubbles`]), then the engine collapses what they freed;
/// the collapses raise the level's error, so the next round may remove more. Whether any
/// bubble went.
fn remove_bubbles_while_progress(
    st: &mut State,
    s: &mut Scratch,
    engine: Engine,
    report: &mut dyn FnMut(usize),
) -> bool {
    let mut any = false;
    while !st.reached() && st.remove_bubbles(st.prune_bound().max(st.bubble_floor_sq)) > 0 {
        any = true;
        collapse(st, s, engine, report);
    }
    any
}

/// Under [`Stage::Handles`], while the run is short of its target: handles within the
/// level's error are cut, thinnest first, one in the first round and twice as many in each
/// round after ([`State::cut_handles`]), then the engine collapses what the cuts freed (the
/// collapses raise the level's error, so the next round may find more). With `pruning`, a
/// cut may cut off a small piece, which is pruned. Whether any handle was cut or piece cut
/// off.
fn cut_handles_while_progress(
    st: &mut State,
    s: &mut Scratch,
    engine: Engine,
    pruning: bool,
    report: &mut dyn FnMut(usize),
) -> bool {
    let handles = (st.handles, st.pruned.components);
    let mut limit = 1;
    while !st.reached() && st.cut_handles(st.prune_bound(), limit, pruning, s) > 0 {
        collapse(st, s, engine, report);
        limit *= 2;
    }
    (st.handles, st.pruned.components) != handles
}

/// The collapses of ladder stage `stage`, just relaxed (not [`Stage::Prune`], which
/// [`descend`] runs itself). False when the level did not need the stage: no swap could be made
/// ([`Stage::Swap`]), no hole was small enough to close ([`Stage::Holes`]), no bubble thin
/// enough to remove ([`Stage::Bubbles`]), or no handle thin enough to cut
/// ([`Stage::Handles`]). `pruning`: whether [`Stage::Prune`] came before (a cut may then cut
/// off a piece within the level's error, which goes).
fn run_stage(
    st: &mut State,
    s: &mut Scratch,
    stage: Stage,
    engine: Engine,
    pruning: bool,
    report: &mut dyn FnMut(usize),
) -> bool {
    // Nothing was collapsible before the stage: without a swap it changed nothing.
    if stage == Stage::Swap {
        return swap_while_progress(st, s, engine, report);
    }
    if stage == Stage::Handles {
        return cut_handles_while_progress(st, s, engine, pruning, report);
    }
    // Likewise: without a bubble to remove, the stage changed nothing.
    if stage == Stage::Bubbles {
        return remove_bubbles_while_progress(st, s, engine, report);
    }
    let (collapses, closed) = (st.collapses, st.closed_holes);
    collapse(st, s, engine, report);
    match stage {
        Stage::Holes if st.closed_holes == closed && st.collapses == collapses => return false,
        // Holes up to the raised error may close; collapses up to it may turn further.
        Stage::Holes => {
            raise_bound_while_progress(st, s, engine, report, hole_bound, |st| st.closed_holes)
        }
        Stage::Turn => {
            raise_bound_while_progress(st, s, engine, report, turn_bound, |st| st.collapses)
        }
        _ => {}
    }
    true
}

/// How many times [`descend`] starts again from the input so that bubbles holding more
/// triangles than a run has left above its target can go ([`Stage::Bubbles`]).
const MAX_BUBBLE_REWINDS: usize = 3;

/// A run down to `target` under the strict rules, then each stage of `stages` in turn while
/// the target is not reached. A stage applies from the triangle count where the rules before
/// it ran out, so every level above is exactly what those rules make.
///
/// [`Stage::Prune`] looks at the components it may remove (their triangles `P`). When the rest
/// of the mesh has gone below the target (the run collapsed it further while the components
/// held their triangles), the run starts again from the input down to `target + P` with the
/// stages before, prunes there, and goes on to the target.
fn descend<'m>(
    mesh: &'m Mesh,
    options: &SimplifyOptions,
    stages: &[Stage],
    target: usize,
    report: &mut dyn FnMut(usize),
) -> (State<'m>, Scratch) {
    let mut st = State::new(mesh, options);
    st.target = target;
    let channels = st.attr.as_ref().map_or(0, |a| a.channels);
    let mut s = Scratch::new(channels);
    collapse(&mut st, &mut s, options.engine, report);
    collapse_while_freed(&mut st, &mut s, options.engine, report);
    let mut pruning = None;
    let (after_stages_began, mut waiting) = (st.live, Vec::new());
    for (i, &stage) in stages.iter().enumerate() {
        if st.reached() {
            break;
        }
        if stage == Stage::Prune {
            let bound = st.prune_bound();
            pruning = Some(bound);
            let pieces: usize = st.pieces(bound).iter().map(|p| p.triangles).sum();
            if pieces == 0 {
                continue;
            }
            let rewind = target + pieces;
            if rewind > st.live {
                (st, s) = descend(mesh, options, &stages[..i], rewind, report);
                st.target = target;
            }
            if st.prune(bound) > 0 {
                collapse(&mut st, &mut s, options.engine, report);
            }
            continue;
        }
        if stage == Stage::Bubbles {
            let rewound = rewind_for_bubbles(&st, mesh, options, &stages[..=i], pruning, report);
            if let Some(found) = rewound {
                (st, s) = found;
                continue;
            }
        }
        if !climb(&mut st, &mut s, stage, options, pruning, report) {
            waiting.push(stage);
        }
    }
    // A stage with nothing to relax when its turn came (no seam vertex where seams cross
    // yet, no hole) may have something once the later ones changed the mesh (bubbles gone,
    // curves shortened): one more turn each, in the ladder's order.
    let progress = st.live < after_stages_began;
    for stage in waiting.into_iter().filter(|_| progress) {
        if st.reached() {
            break;
        }
        climb(&mut st, &mut s, stage, options, pruning, report);
    }
    (st, s)
}

/// [`Stage::Bubbles`], the last of `stages`, on a run started again, as pruning does: when
/// the bubbles within the level's error on `st` hold more triangles than it has left above
/// its target, the run starts again from the input down to the target plus theirs (the
/// stages before included), and they go there under the bound they met on `st`. There they
/// may hold more (less of them collapsed): again from there, [`MAX_BUBBLE_REWINDS`] times at
/// most. The run started again, when it ends with fewer triangles than `st` has.
fn rewind_for_bubbles<'m>(
    st: &State,
    mesh: &'m Mesh,
    options: &SimplifyOptions,
    stages: &[Stage],
    pruning: Option<f64>,
    report: &mut dyn FnMut(usize),
) -> Option<(State<'m>, Scratch)> {
    let (before, stage) = stages.split_at(stages.len() - 1);
    let target = st.target;
    let bound = st.prune_bound();
    let mut held = st.bubble_triangles(bound);
    for _ in 0..MAX_BUBBLE_REWINDS {
        if held == 0 || target + held <= st.live {
            return None;
        }
        let (mut again, mut s) = descend(mesh, options, before, target + held, report);
        again.target = target;
        again.bubble_floor_sq = bound;
        let more = again.bubble_triangles(bound);
        climb(&mut again, &mut s, stage[0], options, pruning, report);
        if again.live < st.live {
            return Some((again, s));
        }
        if more <= held {
            return None;
        }
        held = more;
    }
    None
}

/// Relaxes ladder stage `stage` (not [`Stage::Prune`]) and runs its collapses, recording it
/// in [`State::relaxed`] when it made any; then, as the level's error may have risen, prunes
/// again (under `pruning`, the bound [`Stage::Prune`] used) and removes bubbles (once
/// [`Stage::Bubbles`] is on). False when there was nothing to relax.
fn climb(
    st: &mut State,
    s: &mut Scratch,
    stage: Stage,
    options: &SimplifyOptions,
    pruning: Option<f64>,
    report: &mut dyn FnMut(usize),
) -> bool {
    let from = st.live;
    if !st.relax(stage, options) {
        return false;
    }
    st.relaxed.push(Relaxation {
        stage,
        from_triangles: from,
    });
    if !run_stage(st, s, stage, options.engine, pruning.is_some(), report) {
        st.relaxed.pop();
        return true;
    }
    // Later stages raise the level's error: pieces below it may go now, and bubbles.
    if let Some(bound) = pruning.filter(|_| !st.reached()) {
        st.prune(bound.max(st.prune_bound()));
    }
    if st.bubbling && stage != Stage::Bubbles && !st.reached() {
        let before = st.live;
        if st.remove_bubbles(st.prune_bound()) > 0
            && !st.relaxed.iter().any(|r| r.stage == Stage::Bubbles)
        {
            st.relaxed.push(Relaxation {
                stage: Stage::Bubbles,
                from_triangles: before,
            });
        }
    }
    true
}
