//! The bake pipeline: load -> weld per mesh -> estimate -> scatter -> pack -> write.
