//! The ground-motion records shipped with plumb (the repository's `records/`, provenance in
//! its README), compiled into the application: an installed `plumb` finds them by file name
//! from any folder, with no path of the clone it was built from. El Centro 1940 N-S comes from
//! plumb-excitation, which compiles in that one record from its own folder.
//!
//! A record named by a relative path is looked up on disk first (beside the config, in its
//! parent folder, in the current directory, in `$PLUMB_RECORDS_DIR`); only when no file is
//! found is a shipped record of that file name used ([`crate::config::locate_record`]).

use plumb_excitation::{Record, RecordError, DEFAULT_RECORD, DEFAULT_RECORD_TEXT};

/// (file name, text) of every shipped record, in the order of
/// `plumb_excitation::SHIPPED_RECORDS`.
pub const RECORDS: [(&str, &str); 7] = [
    (DEFAULT_RECORD, DEFAULT_RECORD_TEXT),
    (
        "RSN6_IMPVALL_ELC270.AT2",
        include_str!("../../records/RSN6_IMPVALL_ELC270.AT2"),
    ),
    (
        "RSN6_IMPVALL_ELC-UP.AT2",
        include_str!("../../records/RSN6_IMPVALL_ELC-UP.AT2"),
    ),
    (
        "elcentro_chopra.csv",
        include_str!("../../records/elcentro_chopra.csv"),
    ),
    (
        "RSN753_LOMAP_CLS000.AT2",
        include_str!("../../records/RSN753_LOMAP_CLS000.AT2"),
    ),
    (
        "RSN77_SFERN_PUL164.AT2",
        include_str!("../../records/RSN77_SFERN_PUL164.AT2"),
    ),
    (
        "RSN1690_NORTH_SYL360.AT2",
        include_str!("../../records/RSN1690_NORTH_SYL360.AT2"),
    ),
];

/// The name of the shipped record with file name `name` (exact match), if there is one.
pub fn name(name: &str) -> Option<&'static str> {
    RECORDS.iter().find(|(n, _)| *n == name).map(|(n, _)| *n)
}

/// The shipped record `name` read as its file would be (`.AT2` as PEER AT2, units from the
/// header; anything else as plain text, units from the header): None when no record of that
/// name ships.
pub fn record(name: &str) -> Option<Result<Record, RecordError>> {
    let (n, text) = RECORDS.iter().find(|(n, _)| *n == name)?;
    let at2 = std::path::Path::new(n)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("at2"));
    Some(if at2 {
        Record::parse_at2(text, n, None)
    } else {
        Record::parse_text(text, n, None, None)
    })
}

/// Every shipped record, sorted by file name (the `folder = "records"` suite when no folder
/// of that name is found on disk).
pub fn all() -> Result<Vec<Record>, RecordError> {
    let mut names: Vec<&str> = RECORDS.iter().map(|(n, _)| *n).collect();
    names.sort_unstable();
    names
        .into_iter()
        .filter_map(record)
        .collect::<Result<Vec<_>, _>>()
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_compiled_in_set_is_plumb_excitations_list() {
        let names: Vec<&str> = super::RECORDS.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, plumb_excitation::SHIPPED_RECORDS.to_vec());
        for n in names {
            let r = super::record(n).unwrap().unwrap();
            assert!(r.len() > 100 && r.pga() > 0.0, "{n}");
        }
    }
}
