//! The header checks: what can be refused from the 192 header bytes and the
//! file's length alone, before anything else is read (so a huge or hostile
//! file costs nothing more). Both the opener and the validation pass run them.

use super::error::OpenError;
use super::format::{
    header_crc, Header, FLAGS_REQUIRED_KNOWN, FLAGS_REQUIRED_MASK, HEADER_LEN, MAGIC, MAX_DOF,
    MAX_READ_VERSION, MIN_READ_VERSION, SECTION_ALIGN,
};
use sonnplan_ipc::swap::MAX_GRAPH_VERSION;

/// The header checks that need nothing but the header and the file's length:
/// run before anything is read beyond the header (so a huge or hostile file
/// costs nothing more), and again in validation.
pub(super) fn check_header(h: &Header, file_len: u64) -> Result<(), OpenError> {
    if h.magic != MAGIC {
        return Err(OpenError::BadMagic);
    }
    if !(MIN_READ_VERSION..=MAX_READ_VERSION).contains(&h.version) {
        return Err(OpenError::UnsupportedVersion {
            found: h.version,
            min: MIN_READ_VERSION,
            max: MAX_READ_VERSION,
            hint: if h.version > MAX_READ_VERSION {
                "the file is newer than this build: upgrade sonnplan"
            } else {
                "the file is too old: re-export it with this build"
            },
        });
    }
    let computed = header_crc(h);
    if computed != h.header_crc32 {
        return Err(OpenError::HeaderChecksum {
            stored: h.header_crc32,
            computed,
        });
    }
    if h.file_len > file_len {
        return Err(OpenError::Truncated {
            expected: h.file_len,
            actual: file_len,
        });
    }
    if h.file_len < file_len {
        return Err(OpenError::TrailingBytes {
            expected: h.file_len,
            actual: file_len,
        });
    }
    if !h.file_len.is_multiple_of(SECTION_ALIGN as u64) {
        return Err(OpenError::BadHeader {
            field: "file_len",
            value: h.file_len,
            expected: "a multiple of 64 (the last section is padded)",
        });
    }
    if h.header_len as usize != HEADER_LEN {
        return Err(OpenError::BadHeader {
            field: "header_len",
            value: h.header_len as u64,
            expected: "192 in version 1",
        });
    }
    let unknown_required = h.flags & FLAGS_REQUIRED_MASK & !FLAGS_REQUIRED_KNOWN;
    if unknown_required != 0 {
        return Err(OpenError::UnknownRequiredFlags {
            flags: unknown_required,
        });
    }
    if h.dof == 0 || h.dof > MAX_DOF {
        return Err(OpenError::BadHeader {
            field: "dof",
            value: h.dof as u64,
            expected: "1..=64",
        });
    }
    if h.n_neurons == 0 || h.n_neurons >= u32::MAX as u64 {
        return Err(OpenError::BadHeader {
            field: "n_neurons",
            value: h.n_neurons,
            expected: "1..2^32-1",
        });
    }
    if h.n_edges >= (u32::MAX / 2) as u64 {
        return Err(OpenError::BadHeader {
            field: "n_edges",
            value: h.n_edges,
            expected: "< 2^31",
        });
    }
    if h.section_table_offset != HEADER_LEN as u64 {
        return Err(OpenError::BadHeader {
            field: "section_table_offset",
            value: h.section_table_offset,
            expected: "192 (right after the header)",
        });
    }
    if h.section_count > 1024 {
        return Err(OpenError::BadHeader {
            field: "section_count",
            value: h.section_count as u64,
            expected: "at most 1024",
        });
    }
    if h.graph_version > MAX_GRAPH_VERSION {
        return Err(OpenError::BadHeader {
            field: "graph_version",
            value: h.graph_version,
            expected: "at most 2^53 - 1 (sonnplan_ipc::swap::MAX_GRAPH_VERSION)",
        });
    }
    Ok(())
}
