//! `ridelab fmu build SCENARIO.toml --out car.fmu [--kind plant|controller]`: an FMI 2.0
//! co-simulation FMU of a scenario's vehicle (without its controller) or of its
//! controller (docs/fmi.md).
//!
//! The archive holds `modelDescription.xml` (generated from the unit's variables),
//! `binaries/<platform>/<id>.so` (the `ridelab-fmu` shared library, the same for every
//! FMU) and `resources/unit.toml` (the scenario as run, with the files it names copied
//! to `resources/files/`). The unit is instantiated once from the staged resources
//! before the archive is written, so an FMU that would not instantiate is never
//! written; the archive appears complete or not at all.

use crate::error::{CliError, CliResult};
use ridelab::cosim::embed::{embed, unit_file_text, UNIT_FILE};
use ridelab::cosim::{model_description, Causality, Description, Unit, UnitKind};
use ridelab::scenario::Scenario;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The FMI 2.0 platform folder and shared-library suffix of this build (FMI 2.0.4
/// §2.3: linux64, darwin64, win64).
fn platform() -> CliResult<(&'static str, &'static str)> {
    if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        Ok(("linux64", "so"))
    } else if cfg!(all(target_os = "macos", target_arch = "x86_64")) {
        Ok(("darwin64", "dylib"))
    } else if cfg!(all(target_os = "windows", target_arch = "x86_64")) {
        Ok(("win64", "dll"))
    } else {
        Err(CliError::plain(
            "FMU export: FMI 2.0 names binaries for 64-bit x86 Linux, macOS and Windows only",
        ))
    }
}

/// The built `ridelab-fmu` library: `--library`, else `RIDELAB_FMU_LIBRARY`, else the
/// newest of those beside this executable (where `cargo build` puts both), in its
/// `deps/` (where `cargo test` leaves it) and in `../lib`.
fn find_library(given: Option<&Path>, suffix: &str) -> CliResult<PathBuf> {
    let named = |p: PathBuf, how: &str| {
        if p.is_file() {
            Ok(p)
        } else {
            Err(CliError::plain(format!(
                "{how}{}: no such file",
                p.display()
            )))
        }
    };
    if let Some(p) = given {
        return named(p.to_path_buf(), "--library ");
    }
    if let Some(p) = std::env::var_os("RIDELAB_FMU_LIBRARY") {
        return named(PathBuf::from(p), "RIDELAB_FMU_LIBRARY=");
    }
    let file = match suffix {
        "dll" => "ridelab_fmu.dll".to_string(),
        s => format!("libridelab_fmu.{s}"),
    };
    let dir = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
        .unwrap_or_default();
    let tried: Vec<PathBuf> = [dir.clone(), dir.join("deps"), dir.join("../lib")]
        .into_iter()
        .map(|d| d.join(&file))
        .collect();
    let newest = tried
        .iter()
        .filter_map(|p| {
            let t = std::fs::metadata(p).and_then(|m| m.modified()).ok()?;
            Some((t, p))
        })
        .max_by_key(|(t, _)| *t)
        .map(|(_, p)| p.clone());
    newest.ok_or_else(|| {
        CliError::plain(format!(
            "the FMU library {file} was not found (looked in {}); build it with `cargo build --release -p ridelab-fmu` next to the ridelab binary, or pass --library PATH",
            tried
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })
}

/// A C identifier from the scenario's name and the unit's kind (the model identifier
/// names the shared library inside the FMU).
fn model_identifier(name: &str, kind: UnitKind) -> String {
    let mut id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert_str(0, "ridelab_");
    }
    format!("{id}_{}", kind.as_str())
}

/// Removes the staging directory and the partial archive however `build` ends.
struct Staging {
    dir: PathBuf,
    archive: PathBuf,
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
        let _ = std::fs::remove_file(&self.archive);
    }
}

pub struct BuildArgs<'a> {
    pub scenario: &'a Path,
    pub out: &'a Path,
    pub kind: UnitKind,
    pub overrides: &'a [(String, toml::Value)],
    pub force: bool,
    pub library: Option<&'a Path>,
}

pub fn build(a: &BuildArgs) -> CliResult<()> {
    let f = a.scenario.display().to_string();
    let err = |e: ridelab::Error| CliError::new(&f, e);
    if a.out.extension().and_then(|e| e.to_str()) != Some("fmu") {
        return Err(CliError::plain(format!(
            "--out {}: allowed: a file name ending in .fmu",
            a.out.display()
        )));
    }
    if a.out.is_dir() {
        return Err(CliError::plain(format!(
            "--out {}: is a directory; allowed: a file name ending in .fmu",
            a.out.display()
        )));
    }
    if a.out.exists() && !a.force {
        return Err(CliError::plain(format!(
            "--out {}: exists; pass --force to replace it",
            a.out.display()
        )));
    }
    let (platform, suffix) = platform()?;
    let library = find_library(a.library, suffix)?;
    let s = Scenario::from_file(a.scenario, a.overrides).map_err(err)?;
    if a.kind == UnitKind::Controller
        && matches!(
            s.spec.control,
            ridelab::scenario::schema::ControlSpec::Passive {}
        )
    {
        return Err(err(ridelab::Error::invalid(
            "control.type",
            "is passive: a controller FMU needs a sampled controller (skyhook, fuzzy, PID, LQR, LQG, MPC, NN, open-loop, constant)",
        )));
    }
    let embedded = embed(&s).map_err(err)?;
    let parent = match a.out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !parent.is_dir() {
        return Err(CliError::plain(format!(
            "--out {}: the directory {} does not exist",
            a.out.display(),
            parent.display()
        )));
    }
    let file_name = a
        .out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "unit.fmu".into());
    let pid = std::process::id();
    let staging = Staging {
        dir: parent.join(format!(".{file_name}.staging-{pid}")),
        archive: parent.join(format!(".{file_name}.partial-{pid}")),
    };
    let resources = staging.dir.join("resources");
    std::fs::create_dir_all(resources.join("files")).map_err(|e| CliError::io(&resources, e))?;
    for (source, inside) in &embedded.files {
        let to = resources.join(inside);
        std::fs::copy(source, &to).map_err(|e| CliError::io(source, e))?;
    }
    let unit_text = unit_file_text(a.kind, &s.name, &embedded.tree).map_err(err)?;
    std::fs::write(resources.join(UNIT_FILE), &unit_text)
        .map_err(|e| CliError::io(&resources, e))?;
    // Instantiated exactly as the FMU will be: from the staged resources.
    let unit = Unit::new(a.kind, &embedded.tree, &resources, &s.name).map_err(err)?;
    let id = model_identifier(&s.name, a.kind);
    let description = format!(
        "ridelab {} unit of scenario `{}`{}",
        a.kind.as_str(),
        s.name,
        s.spec
            .description
            .as_ref()
            .map(|d| format!(": {d}"))
            .unwrap_or_default()
    );
    let step = match a.kind {
        UnitKind::Controller => s.controller().map_err(err)?.sample_time().unwrap_or(1e-3),
        UnitKind::Plant => 1e-3,
    };
    let xml = model_description(
        &unit.interface,
        &Description {
            model_identifier: &id,
            model_name: &s.name,
            description: &description,
            stop_time: s.settings.duration,
            step_size: step,
        },
    );
    write_archive(
        &staging.archive,
        &xml,
        &library,
        &format!("binaries/{platform}/{id}.{suffix}"),
        &resources,
        &embedded.files,
        &unit_text,
    )?;
    std::fs::rename(&staging.archive, a.out).map_err(|e| CliError::io(a.out, e))?;
    let count = |c: Causality| {
        unit.interface
            .variables
            .iter()
            .filter(|v| v.causality == c)
            .count()
    };
    println!(
        "wrote {}: {} unit `{}` ({} inputs, {} outputs, {} parameters; GUID {})",
        a.out.display(),
        a.kind.as_str(),
        s.name,
        count(Causality::Input),
        count(Causality::Output),
        count(Causality::Parameter),
        unit.interface.guid
    );
    Ok(())
}

/// The zip archive: entries in a fixed order with a fixed time stamp, so the same
/// scenario and library give the same bytes.
fn write_archive(
    to: &Path,
    xml: &str,
    library: &Path,
    library_entry: &str,
    resources: &Path,
    files: &[(PathBuf, String)],
    unit_text: &str,
) -> CliResult<()> {
    let io = |e: std::io::Error| CliError::io(to, e);
    let zipped = |e: zip::result::ZipError| CliError::io(to, e);
    let file = std::fs::File::create(to).map_err(io)?;
    let mut z = zip::ZipWriter::new(std::io::BufWriter::new(file));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    z.start_file("modelDescription.xml", options)
        .map_err(zipped)?;
    z.write_all(xml.as_bytes()).map_err(io)?;
    let lib = std::fs::read(library).map_err(|e| CliError::io(library, e))?;
    z.start_file(library_entry, options.unix_permissions(0o755))
        .map_err(zipped)?;
    z.write_all(&lib).map_err(io)?;
    z.start_file(format!("resources/{UNIT_FILE}"), options)
        .map_err(zipped)?;
    z.write_all(unit_text.as_bytes()).map_err(io)?;
    for (_, inside) in files {
        let data = std::fs::read(resources.join(inside))
            .map_err(|e| CliError::io(&resources.join(inside), e))?;
        z.start_file(format!("resources/{inside}"), options)
            .map_err(zipped)?;
        z.write_all(&data).map_err(io)?;
    }
    let w = z.finish().map_err(zipped)?;
    let file = w.into_inner().map_err(|e| CliError::io(to, e.error()))?;
    file.sync_all().map_err(io)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_identifiers_are_c_identifiers() {
        assert_eq!(
            model_identifier("sedan-mr", UnitKind::Plant),
            "sedan_mr_plant"
        );
        assert_eq!(
            model_identifier("2 cars", UnitKind::Controller),
            "ridelab_2_cars_controller"
        );
        assert_eq!(model_identifier("", UnitKind::Plant), "ridelab__plant");
    }
}
