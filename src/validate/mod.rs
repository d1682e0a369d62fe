//! Cross-validation against peer codes. [`liggghts`]: the same cases in LIGGGHTS 3.8 and in sablier,
//! side by side (`sablier validate liggghts CASE`).

pub mod clumps;
pub mod hopper;
pub mod liggghts;
