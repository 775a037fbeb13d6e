//! The checked-in header `include/ddwmr.h` is what cbindgen generates from the sources now.
//! To update it after changing the API: `DDWMR_BLESS=1 cargo test -p ddwmr-ffi --test header`.

use std::path::Path;

fn generate() -> String {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen parses the crate");
    let mut out = Vec::new();
    bindings.write(&mut out);
    String::from_utf8(out).expect("UTF-8 header")
}

#[test]
fn header_is_current() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("include/ddwmr.h");
    let now = generate();
    if std::env::var_os("DDWMR_BLESS").is_some() {
        std::fs::write(&path, &now).unwrap();
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == now,
        "include/ddwmr.h is stale: regenerate it with `DDWMR_BLESS=1 cargo test -p ddwmr-ffi --test header` \
         and commit it"
    );
}

/// The header declares every exported function and the storage constants C needs.
#[test]
fn header_declares_the_api() {
    let h = generate();
    for name in [
        "ddwmr_controller_config_default",
        "ddwmr_controller_init",
        "ddwmr_controller_step",
        "ddwmr_controller_reset",
        "ddwmr_controller_enter_safe_state",
        "ddwmr_controller_size",
        "ddwmr_plant_config_default",
        "ddwmr_plant_init",
        "ddwmr_plant_step",
        "ddwmr_plant_state",
        "ddwmr_plant_measure",
        "ddwmr_plant_set_scales",
        "ddwmr_plant_reset",
        "ddwmr_plant_size",
        "ddwmr_hash_init",
        "ddwmr_hash_push",
        "ddwmr_hash_finish",
        "ddwmr_hash_push_measured",
        "ddwmr_controller_step_raw",
        "ddwmr_controller_prime_raw",
        "ddwmr_controller_measurement",
        "ddwmr_plant_sense",
        "ddwmr_plant_rest_sample",
        "ddwmr_sensor_config_ideal",
        "ddwmr_sensor_config_prototype",
        "DdwmrRawSample",
        "DdwmrSensorConfig",
        "ddwmr_status_name",
        "ddwmr_abi_version",
        "#define DDWMR_CONTROLLER_SIZE",
        "#define DDWMR_PLANT_SIZE",
        "#define DDWMR_PRECISION_F64 0",
        "#define DDWMR_PRECISION_F32 1",
        "uint32_t precision;",
        "DDWMR_ALIGNED(16) DdwmrController",
        "DDWMR_ALIGNED(16) DdwmrPlant",
    ] {
        assert!(h.contains(name), "header lacks {name}");
    }
}
