//! Both CSV readers (the interface's columns and the Vicon Nexus export) on arbitrary bytes.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use rt_node::recording::{interface_csv, nexus_csv};

fuzz_target!(|data: &[u8]| {
    for result in [
        interface_csv::parse(data, Path::new("fuzz.csv")),
        nexus_csv::parse(data, Path::new("fuzz.csv")),
    ] {
        if let Err(e) = result {
            assert!(!e.to_string().contains('\n'), "not one line: {e}");
        }
    }
});
