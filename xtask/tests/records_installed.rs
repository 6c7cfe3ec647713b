//! The records an installed `plumb` finds away from the clone: the shipped set compiled into
//! the application, `$PLUMB_RECORDS_DIR` before it, a file on disk before both. One test in
//! its own binary, as it sets an environment variable (`scripts/install-check.sh` runs the
//! installed binary itself).

mod common;
use common::{empty_dir, workspace};

use xtask::config::{self, RecordLocation};

fn read(p: &std::path::Path) -> plumb_excitation::Record {
    plumb_excitation::Record::read(p).unwrap()
}

#[test]
fn shipped_records_come_from_the_binary_then_plumb_records_dir_then_disk() {
    // a config far from the clone: nothing named records/ beside it or above it
    let dir = empty_dir("installed").join("a").join("b");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("x.toml");
    std::env::remove_var("PLUMB_RECORDS_DIR");
    for (file, name) in [
        ("records/RSN77_SFERN_PUL164.AT2", "RSN77_SFERN_PUL164.AT2"),
        ("RSN6_IMPVALL_ELC180.AT2", "RSN6_IMPVALL_ELC180.AT2"),
        ("elsewhere/elcentro_chopra.csv", "elcentro_chopra.csv"),
    ] {
        assert_eq!(
            config::locate_record(&cfg, file),
            Ok(RecordLocation::Shipped(name)),
            "{file}"
        );
        // the compiled-in record is the repository's file, sample for sample
        let shipped = xtask::shipped::record(name).unwrap().unwrap();
        let on_disk = read(&workspace().join("records").join(name));
        assert_eq!(shipped.accel_mps2, on_disk.accel_mps2, "{name}");
        assert_eq!(shipped.dt, on_disk.dt, "{name}");
    }
    // a name that ships nowhere: every path tried, none of them in the clone
    let tried = config::locate_record(&cfg, "records/RSN9999_NONE.AT2").unwrap_err();
    let clone = workspace();
    assert!(tried.iter().all(|p| !p.starts_with(&clone)), "{tried:?}");

    // $PLUMB_RECORDS_DIR comes before the shipped record of the same name
    let mine = empty_dir("installed-mine");
    let text = xtask::shipped::RECORDS[5].1;
    let name = xtask::shipped::RECORDS[5].0;
    std::fs::write(mine.join(name), text).unwrap();
    std::env::set_var("PLUMB_RECORDS_DIR", &mine);
    assert_eq!(
        config::locate_record(&cfg, &format!("records/{name}")),
        Ok(RecordLocation::File(mine.join(name)))
    );
    // and a file beside the config before it
    std::fs::create_dir_all(dir.join("records")).unwrap();
    std::fs::write(dir.join("records").join(name), xtask::shipped::RECORDS[5].1).unwrap();
    assert_eq!(
        config::locate_record(&cfg, &format!("records/{name}")),
        Ok(RecordLocation::File(dir.join("records").join(name)))
    );
    std::env::remove_var("PLUMB_RECORDS_DIR");

    // an experiment there runs a shipped record by the repository's relative path
    let text = "name = \"away\"\n[structure]\nstories = 2\nmasses_kg = 1.0e5\nstiffnesses_n_per_m = 5.0e7\nheights_m = 3.0\n[structure.damping]\nkind = \"modal\"\nratios = [0.02]\n[sensors]\nkind = \"absolute_acceleration\"\nfloors = [2]\n[controller_fragility]\nbuildings = 0\n[[controllers]]\nname = \"uncontrolled\"\nkind = \"none\"\n[[excitations]]\nname = \"loma-prieta\"\nkind = \"record\"\nfile = \"records/RSN753_LOMAP_CLS000.AT2\"\nwindow_s = [0.0, 2.0]\n";
    let exp = config::parse(&cfg, text).unwrap();
    let out = dir.join("out");
    let done = xtask::run_experiment(&exp, &out, &common::quiet(&out)).unwrap();
    assert!(done.summary.excitations[0]
        .description
        .contains("RSN753_LOMAP_CLS000.AT2"));
    // a folder suite named `records` with no such folder: the shipped set
    assert_eq!(
        xtask::shipped::all().unwrap().len(),
        plumb_excitation::SHIPPED_RECORDS.len()
    );
    let _ = std::fs::remove_dir_all(dir.parent().unwrap().parent().unwrap());
    let _ = std::fs::remove_dir_all(&mine);
}
