//! Several sensors, one stage: the pure core of fusing sensor nodes (issue 28). [`pairs`]
//! meets the walker's joints seen by a node and by the reference view at the same moments;
//! [`walk`] places the node on the stage from those pairs; [`fuse`] makes the views' bodies at
//! one moment into one body per person.

pub mod fuse;
pub mod pairs;
pub mod walk;
