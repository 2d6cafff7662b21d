//! Several sensors, one stage: the pure core of fusing sensor nodes (issue 28). [`pairs`]
//! meets the walker's joints seen by a node and by the reference view at the same moments;
//! [`walk`] places the node on the stage from those pairs; [`fuse`] makes the views' bodies at
//! one moment into one body per person; [`live`] does it to the nodes' newest frames, moment
//! by moment, for the pipeline; [`placing`] runs the walk calibration on the nodes' frames.
//! [`again`] fuses a take's kept node streams again with the places now. [`source`] is the
//! imperative shell: the "Sensors (fused)" source and the walk's recording.

pub mod again;
pub mod fuse;
pub mod live;
pub mod pairs;
pub mod placing;
pub mod source;
pub mod walk;
