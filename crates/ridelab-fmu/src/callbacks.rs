//! The master's logger, called safely. The logger is printf-style (its message is a
//! format, and C masters format it with the variadic arguments), but some masters
//! (FMPy) print the format as it is and ignore the arguments. So the message itself is
//! passed as the format with no arguments, every `%` doubled: a printf-style master
//! prints it unchanged and reads no argument, and one that prints the format shows the
//! text (with `%%` for a percent sign). Interior NULs are replaced.

use crate::fmi2::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status,
};
use std::ffi::{CStr, CString};

/// The logger and environment of fmi2CallbackFunctions, copied at instantiation (the
/// master's struct need not outlive the call).
pub struct Logger {
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
}

impl Logger {
    pub fn new(functions: Option<&fmi2CallbackFunctions>) -> Self {
        match functions {
            Some(f) => Self {
                logger: f.logger,
                env: f.component_environment,
            },
            None => Self {
                logger: None,
                env: std::ptr::null_mut(),
            },
        }
    }

    pub fn log(&self, instance: &CStr, status: fmi2Status, category: &str, message: &str) {
        let Some(logger) = self.logger else {
            return;
        };
        let category = CString::new(category.replace('\0', " ")).unwrap_or_default();
        let format =
            CString::new(message.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
        // SAFETY: `logger` is the master's fmi2CallbackLogger, given to fmi2Instantiate for
        // this instance and valid for its lifetime (FMI 2.0.4 §2.1.5). Every pointer passed
        // is a NUL-terminated string that lives until the call returns; the format has no
        // conversion (every % is doubled), so no variadic argument is read.
        unsafe {
            logger(
                self.env,
                instance.as_ptr(),
                status,
                category.as_ptr(),
                format.as_ptr(),
            );
        }
    }
}
