//! Porous flow split over ranks ([`crate::decomposition`]): how the exchange
//! keeps every rank's ghosts as their owners' particles and decides together.
//!
//! A ghost three supports deep holds its owner's fields at the start of the
//! exchange, but what is derived from its neighbours is right only as deep as
//! those neighbours reach. So each value a particle reads of its neighbours
//! is made right on every ghost before it is read: the sources' and the
//! receivers' scales of a sub-step, the masses after it (with who exchanged
//! and who is doomed, which the next evaluation and the hand-over read), and
//! the expulsion velocities emission reads. The bounds on the sub-steps and
//! the exchange interval are maxima over every rank's own particles, and a
//! hand-over or an emission anywhere is known everywhere, so every rank takes
//! the same sub-steps on the same steps, and one rank's run is the same.

use crate::pipeline::StepContext;
use crate::decomposition::Reduce;
use crate::{Real, Vec3};

/// Whether `local` holds on any rank.
pub(super) fn any(ctx: &mut StepContext, local: bool) -> bool {
    ctx.decomposition.as_deref_mut().map_or(local, |d| d.any(local))
}

/// The largest `local` over the ranks.
pub(super) fn max(ctx: &mut StepContext, local: Real) -> Real {
    match ctx.decomposition.as_deref_mut() {
        Some(d) => d.reduce(crate::real_to_f64(local), Reduce::Max) as Real,
        None => local,
    }
}

/// The ghosts' entries of `values` as their owners have them.
pub(super) fn refresh(ctx: &mut StepContext, values: &mut [Real]) {
    if let Some(d) = ctx.decomposition.as_deref_mut() {
        d.refresh_values(values);
    }
}

/// The ghosts' vectors as their owners have them.
pub(super) fn refresh_vectors(ctx: &mut StepContext, vectors: &mut [Vec3]) {
    if let Some(d) = ctx.decomposition.as_deref_mut() {
        d.refresh_vectors_and_values(&mut [vectors], &mut []);
    }
}
