//! One run: the shared state is set up, the chosen engine collapses, the state is assembled
//! into the output.

use curvlod_mesh::{Mesh, Progress};

use crate::greedy::Greedy;
use crate::passes::Passes;
use crate::state::State;
use crate::validity::Scratch;
use crate::{DecimateError, Engine, Seams, Simplified, SimplifyOptions};

/// Simplifies `mesh` with the engine `options.engine` asks for.
pub(crate) fn run(
    mesh: &Mesh,
    options: &SimplifyOptions,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Simplified, DecimateError> {
    let mut st = State::new(mesh, options);
    let channels = st.attr.as_ref().map_or(0, |a| a.channels);
    let mut s = Scratch::new(channels);
    let (input_triangles, target_triangles) = (mesh.triangle_count(), st.target);
    let total = input_triangles.saturating_sub(target_triangles) as u64;
    let mut report = |triangles: usize| {
        progress(Progress::new(
            "simplify",
            input_triangles.saturating_sub(triangles) as u64,
            total,
        ))
    };
    report(st.live);
    let mut collapse = |st: &mut State, s: &mut Scratch| match options.engine {
        Engine::Greedy => Greedy::new(st).run(st, s, &mut report),
        Engine::Passes => Passes::new(st).run(st, s, &mut report),
    };
    collapse(&mut st, &mut s);
    if options.seams == Seams::Auto && !st.reached() && st.go_permissive(options) {
        collapse(&mut st, &mut s);
    }
    report(st.live);
    let blocked = if st.reached() {
        crate::Refusals::default()
    } else {
        st.census(&mut s)
    };
    st.finish(blocked)
}
