//! Writers: JSON summaries, HDF5 files, tables. They only observe results.

pub mod table;
