//! One FMU instance: the co-simulation unit with the master's callbacks, its name and
//! its logging switch. Safe code; the FFI layer (lib.rs) owns the pointer.

use crate::callbacks::Logger;
use crate::fmi2::{fmi2Status, FMI2_ERROR, FMI2_OK};
use ridelab::cosim::embed::{read_unit_file, UNIT_FILE};
use ridelab::cosim::{Unit, UnitKind};
use std::ffi::CString;

pub struct Instance {
    pub name: CString,
    pub logger: Logger,
    pub logging_on: bool,
    pub unit: Unit,
    /// Status of the last doStep (fmi2GetStatus).
    pub last_step: fmi2Status,
}

impl Instance {
    /// Loads the unit from the unpacked FMU's resources folder and checks that it is
    /// the one `guid` (from modelDescription.xml) describes.
    pub fn load(
        name: &str,
        guid: &str,
        resources: &std::path::Path,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Self, String> {
        let file = resources.join(UNIT_FILE);
        let text = ridelab::input::read_text(&file)
            .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
        let (kind, unit_name, tree) =
            read_unit_file(&text).map_err(|e| format!("{}: {e}", file.display()))?;
        let unit = Unit::new(kind, &tree, resources, &unit_name)
            .map_err(|e| format!("{}: {e}", file.display()))?;
        if unit.interface.guid != guid {
            return Err(format!(
                "this FMU's unit has GUID {} but the master passed {guid}: modelDescription.xml and resources/{UNIT_FILE} do not belong together, or this library is from another ridelab build than the `ridelab fmu build` that wrote them (rebuild both together)",
                unit.interface.guid
            ));
        }
        let kind_name = match kind {
            UnitKind::Plant => "plant",
            UnitKind::Controller => "controller",
        };
        let inst = Self {
            name: CString::new(name.replace('\0', " ")).unwrap_or_default(),
            logger,
            logging_on,
            unit,
            last_step: FMI2_OK,
        };
        inst.debug(&format!(
            "instantiated the {kind_name} unit `{unit_name}` ({} variables)",
            inst.unit.interface.variables.len()
        ));
        Ok(inst)
    }

    /// Logs an error (always, whatever the logging switch: the master must learn why
    /// a call failed) and returns fmi2Error.
    pub fn error(&self, call: &str, message: &str) -> fmi2Status {
        self.logger.log(
            &self.name,
            FMI2_ERROR,
            "logStatusError",
            &format!("{call}: {message}"),
        );
        FMI2_ERROR
    }

    /// A debug message, when logging is on.
    pub fn debug(&self, message: &str) {
        if self.logging_on {
            self.logger.log(&self.name, FMI2_OK, "logAll", message);
        }
    }
}
