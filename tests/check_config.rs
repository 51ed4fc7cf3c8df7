//! `glide check-config`: every shipped config is valid, and each kind of bad config exits 2
//! with an error naming the file, the key path and the line.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fleet key where the shipped vehicle files look for it (`fleet.key` beside them).
fn fleet_key(dir: &Path) {
    glide_link::keygen(&dir.join("fleet.key")).unwrap();
}

fn check(path: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_glide")).arg("check-config").arg(path).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The UGV config and the fleet file it names in a temp folder, one line of `file`
/// (`ugv.toml` or `fleet.toml`) replaced: the folder, the UGV config's path (`bad.toml`)
/// and the replaced line's number.
fn variant_in(file: &str, from: &str, to: &str) -> (tempfile::TempDir, PathBuf, usize) {
    let dir = tempfile::tempdir().unwrap();
    let mut line = 0;
    for (name, target) in [("ugv.toml", "bad.toml"), ("fleet.toml", "fleet.toml")] {
        let src = std::fs::read_to_string(root().join("config").join(name)).unwrap();
        let out = if name == file {
            line = src.lines().position(|l| l == from).unwrap_or_else(|| panic!("`{from}` not in config/{name}")) + 1;
            src.lines().map(|l| if l == from { to } else { l }).collect::<Vec<_>>().join("\n")
        } else {
            src
        };
        std::fs::write(dir.path().join(target), out).unwrap();
    }
    fleet_key(dir.path());
    let path = dir.path().join("bad.toml");
    (dir, path, line)
}

/// [`variant_in`] the UGV config.
fn variant(from: &str, to: &str) -> (tempfile::TempDir, PathBuf, usize) {
    variant_in("ugv.toml", from, to)
}

fn assert_rejected_in(file: &str, from: &str, to: &str, key_path: &str) {
    let (_dir, path, line) = variant_in(file, from, to);
    let (code, err) = check(&path);
    assert_eq!(code, 2, "exit code for `{to}`: {err}");
    let shown = if file == "ugv.toml" { "bad.toml" } else { file };
    assert!(err.contains(&format!("{shown}:{line}:")), "{shown}:{line} not named in: {err}");
    assert!(err.contains(&format!("`{key_path}`")), "key path `{key_path}` not named in: {err}");
}

fn assert_rejected(from: &str, to: &str, key_path: &str) {
    assert_rejected_in("ugv.toml", from, to, key_path);
}

#[test]
fn shipped_configs_are_valid() {
    for entry in std::fs::read_dir(root().join("config")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // sim.toml is the simulator's own file, checked by its tests; fleet.toml is checked
        // with every vehicle file that names it.
        if path.extension().is_some_and(|e| e == "toml") && name != "sim.toml" && name != "fleet.toml" {
            // Beside the fleet file and a fleet key of their own, as on a provisioned vehicle.
            let dir = tempfile::tempdir().unwrap();
            std::fs::copy(root().join("config/fleet.toml"), dir.path().join("fleet.toml")).unwrap();
            std::fs::copy(&path, dir.path().join(&name)).unwrap();
            fleet_key(dir.path());
            let (code, err) = check(&dir.path().join(&name));
            assert_eq!(code, 0, "{name}: {err}");
        }
    }
}

#[test]
fn the_fleets_operating_area_is_checked_in_either_form() {
    let enu = "# area_enu_m = [[-100.0, -100.0], [100.0, -100.0], [100.0, 100.0], [-100.0, 100.0]]";
    let wgs =
        "# area_wgs84_deg = [[32.8792, -117.2351], [32.8792, -117.2329], [32.8810, -117.2329], [32.8810, -117.2351]]";
    for line in [enu, wgs] {
        let (_dir, path, _) = variant_in("fleet.toml", line, line.trim_start_matches("# "));
        let (code, err) = check(&path);
        assert_eq!(code, 0, "{line}: {err}");
    }
    let bowtie = "area_enu_m = [[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]]";
    assert_rejected_in("fleet.toml", enu, bowtie, "area_enu_m");
}

#[test]
fn unknown_key_names_key_and_line() {
    assert_rejected("max_speed_mps = 2.0", "max_sped_mps = 2.0", "ugv.max_sped_mps");
}

#[test]
fn wrong_type_names_key_and_line() {
    assert_rejected("max_speed_mps = 2.0", "max_speed_mps = \"fast\"", "ugv.max_speed_mps");
}

#[test]
fn out_of_range_names_key_and_line() {
    assert_rejected("max_speed_mps = 2.0", "max_speed_mps = 50.0", "ugv.max_speed_mps");
    assert_rejected_in("fleet.toml", "latitude_deg = 32.8801", "latitude_deg = 132.0", "datum.latitude_deg");
}

#[test]
fn unknown_enum_value_names_key_and_line() {
    assert_rejected_in("fleet.toml", "role = \"uav-scout\"", "role = \"boat\"", "vehicles[2].role");
}

#[test]
fn syntax_error_names_line() {
    let (_dir, path, line) = variant("max_speed_mps = 2.0", "max_speed_mps = = 2.0");
    let (code, err) = check(&path);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("bad.toml:{line}:")), "{err}");
}

#[test]
fn missing_file_exits_2() {
    let (code, err) = check(Path::new("/nonexistent/glide.toml"));
    assert_eq!(code, 2);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn the_fleet_file_is_checked_with_the_vehicle_file() {
    // A duplicate vehicle id in the fleet file: refused, naming the fleet file, key and line.
    assert_rejected_in("fleet.toml", "id = 3", "id = 2", "vehicles[2].id");
    // A fleet file that is not there: refused, naming it.
    let (dir, path, _) = variant("max_speed_mps = 2.0", "max_speed_mps = 2.0");
    std::fs::remove_file(dir.path().join("fleet.toml")).unwrap();
    let (code, err) = check(&path);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("fleet.toml") && err.contains("cannot read"), "{err}");
}

#[test]
fn a_uavs_signing_key_is_checked_as_run_checks_it() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(root().join("config/fleet.toml"), dir.path().join("fleet.toml")).unwrap();
    fleet_key(dir.path());
    let key = dir.path().join("mavlink.key");
    let src = std::fs::read_to_string(root().join("config/uav-scout.toml")).unwrap();
    let commented = "# key_path = \"/etc/glide/mavlink.key\"";
    assert!(src.contains(commented), "uav-scout.toml shows the key_path line");
    let config = dir.path().join("uav-scout.toml");
    std::fs::write(&config, src.replace(commented, &format!("key_path = \"{}\"", key.display()))).unwrap();
    let check_with = |bytes: Option<&[u8]>, mode: u32| {
        let _ = std::fs::remove_file(&key);
        if let Some(b) = bytes {
            std::fs::write(&key, b).unwrap();
            std::fs::set_permissions(&key, std::fs::Permissions::from_mode(mode)).unwrap();
        }
        check(&config)
    };
    let (code, err) = check_with(None, 0o600);
    assert_eq!(code, 2, "a missing key: {err}");
    assert!(err.contains("autopilot.signing.key_path") && err.contains("cannot read signing key"), "{err}");
    let (code, err) = check_with(Some(&[7u8; 32]), 0o644);
    assert_eq!(code, 2, "a key others can read: {err}");
    assert!(err.contains("chmod 600"), "{err}");
    let (code, err) = check_with(Some(&[7u8; 31]), 0o600);
    assert_eq!(code, 2, "a key of 31 bytes: {err}");
    assert!(err.contains("32 raw bytes"), "{err}");
    let (code, err) = check_with(Some(&[7u8; 32]), 0o600);
    assert_eq!(code, 0, "a good key: {err}");
}

#[test]
fn a_uavs_signing_key_file_is_checked_as_run_would() {
    use std::os::unix::fs::PermissionsExt;
    let line = "# key_path = \"/etc/glide/mavlink.key\"  # File holding the key (32 raw bytes or 64 hex digits)";
    let dir = tempfile::tempdir().unwrap();
    let key = dir.path().join("mavlink.key");
    let scout = std::fs::read_to_string(root().join("config/uav-scout.toml")).unwrap();
    assert!(scout.contains(line), "the shipped scout config names a key path in a comment");
    let with_key = scout.replace(line, &format!("key_path = \"{}\"", key.display()));
    std::fs::write(dir.path().join("scout.toml"), with_key).unwrap();
    std::fs::copy(root().join("config/fleet.toml"), dir.path().join("fleet.toml")).unwrap();
    fleet_key(dir.path());
    let path = dir.path().join("scout.toml");
    let (code, err) = check(&path);
    assert!(code == 2 && err.contains("autopilot.signing.key_path"), "missing key: {code} {err}");
    std::fs::write(&key, [7u8; 32]).unwrap();
    std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o644)).unwrap();
    let (code, err) = check(&path);
    assert!(code == 2 && err.contains("autopilot.signing.key_path"), "mode 644: {code} {err}");
    std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
    let (code, err) = check(&path);
    assert_eq!(code, 0, "a good key: {err}");
}

#[test]
fn the_links_fleet_key_is_checked_as_run_loads_it() {
    use std::os::unix::fs::PermissionsExt;
    let (dir, path, _) = variant("max_speed_mps = 2.0", "max_speed_mps = 2.0");
    let key = dir.path().join("fleet.key");
    assert_eq!(check(&path).0, 0, "a key of mode 600 beside the file");
    std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o640)).unwrap();
    let (code, err) = check(&path);
    assert_eq!(code, 2, "a key its group can read: {err}");
    assert!(err.contains("`link.key_file`") && err.contains("640") && err.contains("chmod 600"), "{err}");
    std::fs::write(&key, "not a key\n").unwrap();
    std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
    let (code, err) = check(&path);
    assert!(code == 2 && err.contains("64 hexadecimal digits") && !err.contains("not a key"), "{err}");
    std::fs::remove_file(&key).unwrap();
    let (code, err) = check(&path);
    assert!(code == 2 && err.contains("`link.key_file`"), "a missing key: {err}");
    // A bad endpoint is a config error at its line.
    assert_rejected("listen = [\"tcp/127.0.0.1:7447\"]", "listen = [\"udp/127.0.0.1:7447\"]", "link.listen[0]");
}

#[test]
fn keygen_writes_a_key_of_mode_600_and_never_overwrites_one() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let key = dir.path().join("fleet.key");
    let keygen = || Command::new(env!("CARGO_BIN_EXE_glide")).args(["keygen", "--out"]).arg(&key).output().unwrap();
    let out = keygen();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::metadata(&key).unwrap().permissions().mode() & 0o777, 0o600);
    let text = std::fs::read_to_string(&key).unwrap();
    assert_eq!(text.trim_end().len(), 64);
    assert!(!String::from_utf8_lossy(&out.stdout).contains(text.trim_end()), "the key is never printed");
    let again = keygen();
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("already exists"));
    assert_eq!(std::fs::read_to_string(&key).unwrap(), text, "the first key stays");
}
