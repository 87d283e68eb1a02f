//! What drives a scene from outside its particles' own physics: the jets that
//! emit particles, the control particles and their keyframed paths, the
//! keyframe tracks on time or temperature (thesis 7.2.1), and the per-particle
//! behaviour weights evaluated from them.

pub mod control;
pub mod emitters;
pub mod timeline;
pub mod weights;
