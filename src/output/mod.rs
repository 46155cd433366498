//! Writers: JSON summaries, HDF5 files, tables. They only observe results.

pub mod checkpoint;
pub mod direct_calibration_table;
pub mod figures;
pub mod flyby_hdf5;
pub mod h5file;
pub mod hdf5;
pub mod kick_response_hdf5;
pub mod kick_response_table;
pub mod lock;
pub mod orbit_checkpoint;
pub mod orbit_ensemble;
pub mod overwrite;
pub mod partial;
pub mod plot;
pub mod rare_events;
pub mod run_json;
pub mod run_table;
pub mod scan_hdf5;
pub mod scan_table;
pub mod stdout;
pub mod table;
pub mod temporary;
