//! Every defect class is refused with its own error. Each test writes the
//! mutated image to a real file and opens it as the service would.
//!
//! Mutations that should reach a structural check are "resealed" (checksums
//! recomputed), otherwise the payload checksum would catch them first.

use crate::support;
use sonnplan::graph::file::format::{reseal, Header, SectionEntry, HEADER_LEN, SECTION_ENTRY_LEN};
use sonnplan::graph::file::{GraphFile, OpenError, ReadOptions, SectionKind};

fn good_image() -> Vec<u8> {
    support::synth_image(120, 11)
}

fn header(img: &[u8]) -> Header {
    bytemuck::pod_read_unaligned(&img[..HEADER_LEN])
}

fn set_header(img: &mut [u8], h: &Header) {
    img[..HEADER_LEN].copy_from_slice(bytemuck::bytes_of(h));
}

fn table(img: &[u8]) -> Vec<SectionEntry> {
    let h = header(img);
    (0..h.section_count as usize)
        .map(|i| {
            let o = HEADER_LEN + i * SECTION_ENTRY_LEN;
            bytemuck::pod_read_unaligned(&img[o..o + SECTION_ENTRY_LEN])
        })
        .collect()
}

fn entry_pos(img: &[u8], kind: SectionKind) -> (usize, SectionEntry) {
    let (i, e) = table(img)
        .into_iter()
        .enumerate()
        .find(|(_, e)| e.kind == kind.code())
        .expect("section present");
    (HEADER_LEN + i * SECTION_ENTRY_LEN, e)
}

fn set_entry(img: &mut [u8], pos: usize, e: &SectionEntry) {
    img[pos..pos + SECTION_ENTRY_LEN].copy_from_slice(bytemuck::bytes_of(e));
}

fn put_u32(img: &mut [u8], at: usize, v: u32) {
    img[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

fn get_u32(img: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(img[at..at + 4].try_into().unwrap())
}

/// The first neuron with at least `degree` neighbours, and the byte position
/// of its neighbour list.
fn neighbour_list(img: &[u8], degree: u32) -> (usize, usize) {
    let (_, off) = entry_pos(img, SectionKind::CsrOffsets);
    let (_, nb) = entry_pos(img, SectionKind::CsrNeighbors);
    let at = |i: usize| get_u32(img, off.offset as usize + 4 * i);
    let n = header(img).n_neurons as usize;
    let i = (0..n).find(|&i| at(i + 1) - at(i) >= degree).unwrap();
    (i, nb.offset as usize + 4 * at(i) as usize)
}

/// Writes `img` to a file and opens it.
fn open_img(img: &[u8], opts: ReadOptions) -> Result<GraphFile, OpenError> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.sonn");
    std::fs::write(&p, img).unwrap();
    GraphFile::open_with(&p, opts)
}

fn open_err(img: &[u8]) -> OpenError {
    open_img(img, ReadOptions::default()).expect_err("mutated file must be refused")
}

#[test]
fn the_unmutated_image_opens() {
    open_img(
        &good_image(),
        ReadOptions {
            expect_dof: Some(6),
        },
    )
    .unwrap();
}

#[test]
fn truncated() {
    let img = good_image();
    for cut in [
        0,
        10,
        HEADER_LEN - 1,
        HEADER_LEN + 5,
        img.len() / 2,
        img.len() - 1,
    ] {
        let e = open_err(&img[..cut]);
        assert!(
            matches!(e, OpenError::Truncated { .. }),
            "cut at {cut}: {e}"
        );
    }
}

#[test]
fn trailing_bytes() {
    let mut img = good_image();
    img.extend_from_slice(&[0; 64]);
    assert!(matches!(open_err(&img), OpenError::TrailingBytes { .. }));
}

#[test]
fn flipped_byte_in_each_section() {
    let img = good_image();
    let t = table(&img);
    // Every required kind is there (optional ones depend on the writer's inputs).
    for k in SectionKind::ALL.iter().filter(|k| k.required()) {
        assert!(t.iter().any(|e| e.kind == k.code()), "{k} missing");
    }
    for e in &t {
        if e.len == 0 {
            continue;
        }
        let mut m = img.clone();
        m[(e.offset + e.len / 2) as usize] ^= 0x10;
        let err = open_err(&m);
        assert!(
            matches!(err, OpenError::PayloadChecksum { .. }),
            "section {}: {err}",
            e.kind
        );
    }
    // The section table is covered by the payload checksum too.
    let mut m = img.clone();
    m[HEADER_LEN + 9] ^= 1;
    assert!(matches!(open_err(&m), OpenError::PayloadChecksum { .. }));
    // A header field (graph version) by the header checksum.
    let mut m = img.clone();
    m[152] ^= 1;
    assert!(matches!(open_err(&m), OpenError::HeaderChecksum { .. }));
}

#[test]
fn wrong_magic() {
    let mut img = good_image();
    img[0] = b'X';
    assert!(matches!(open_err(&img), OpenError::BadMagic));
}

#[test]
fn future_and_past_versions_say_which_versions_are_read() {
    use sonnplan::graph::file::{MAX_READ_VERSION, MIN_READ_VERSION};
    for v in [0u32, MAX_READ_VERSION + 1, 99] {
        let mut img = good_image();
        let mut h = header(&img);
        h.version = v;
        set_header(&mut img, &h);
        reseal(&mut img);
        let e = open_err(&img);
        assert!(
            matches!(e, OpenError::UnsupportedVersion { found, .. } if found == v),
            "{e}"
        );
        let reads = format!("reads versions {MIN_READ_VERSION}..={MAX_READ_VERSION}");
        assert!(e.to_string().contains(&reads), "{e}");
    }
}

#[test]
fn unknown_required_flag() {
    let mut img = good_image();
    let mut h = header(&img);
    h.flags |= 1 << 40;
    set_header(&mut img, &h);
    reseal(&mut img);
    assert!(matches!(
        open_err(&img),
        OpenError::UnknownRequiredFlags { .. }
    ));
    // An unknown informative flag is fine.
    let mut img = good_image();
    let mut h = header(&img);
    h.flags |= 1 << 7;
    set_header(&mut img, &h);
    reseal(&mut img);
    open_img(&img, ReadOptions::default()).unwrap();
}

#[test]
fn bad_header_fields() {
    let mut img = good_image();
    let mut h = header(&img);
    h.dof = 0;
    set_header(&mut img, &h);
    reseal(&mut img);
    assert!(matches!(
        open_err(&img),
        OpenError::BadHeader { field: "dof", .. }
    ));
}

#[test]
fn neighbour_index_out_of_range() {
    let mut img = good_image();
    let n = header(&img).n_neurons as u32;
    let (_, e) = entry_pos(&img, SectionKind::CsrNeighbors);
    put_u32(&mut img, e.offset as usize + 8, n);
    reseal(&mut img);
    let err = open_err(&img);
    assert!(
        matches!(
            err,
            OpenError::IndexOutOfRange {
                what: "neighbour",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn neighbour_list_not_ascending() {
    let mut img = good_image();
    // A neuron with at least two neighbours: its first two swapped.
    let (i, s) = neighbour_list(&img, 2);
    let (a, b) = (get_u32(&img, s), get_u32(&img, s + 4));
    put_u32(&mut img, s, b);
    put_u32(&mut img, s + 4, a);
    reseal(&mut img);
    assert!(matches!(open_err(&img), OpenError::NotAscending { neuron } if neuron == i));
}

#[test]
fn offsets_inconsistent() {
    let mut img = good_image();
    let (_, off) = entry_pos(&img, SectionKind::CsrOffsets);
    put_u32(&mut img, off.offset as usize + 4 * 5, 100_000);
    reseal(&mut img);
    assert!(matches!(open_err(&img), OpenError::BadOffsets { .. }));
}

#[test]
fn csr_edge_index_wrong() {
    let mut img = good_image();
    let (_, ce) = entry_pos(&img, SectionKind::CsrEdge);
    let v = get_u32(&img, ce.offset as usize);
    put_u32(&mut img, ce.offset as usize, v + 1);
    reseal(&mut img);
    assert!(matches!(open_err(&img), OpenError::EdgeMismatch { .. }));
}

#[test]
fn misaligned_section() {
    let mut img = good_image();
    let (pos, mut e) = entry_pos(&img, SectionKind::Weights);
    e.offset += 4;
    set_entry(&mut img, pos, &e);
    reseal(&mut img);
    assert!(matches!(
        open_err(&img),
        OpenError::SectionMisaligned { .. }
    ));
}

#[test]
fn section_out_of_bounds() {
    let mut img = good_image();
    let (pos, mut e) = entry_pos(&img, SectionKind::KdPoints);
    e.offset = img.len() as u64;
    set_entry(&mut img, pos, &e);
    reseal(&mut img);
    assert!(matches!(
        open_err(&img),
        OpenError::SectionOutOfBounds { .. }
    ));
}

#[test]
fn section_overlap() {
    let mut img = good_image();
    let (_, w) = entry_pos(&img, SectionKind::Weights);
    let (pos, mut e) = entry_pos(&img, SectionKind::KdPoints);
    e.offset = w.offset;
    set_entry(&mut img, pos, &e);
    reseal(&mut img);
    assert!(matches!(open_err(&img), OpenError::SectionOverlap { .. }));
}

#[test]
fn section_wrong_size() {
    let mut img = good_image();
    let (pos, mut e) = entry_pos(&img, SectionKind::EdgeSweep);
    e.count -= 1;
    e.len -= 32;
    set_entry(&mut img, pos, &e);
    reseal(&mut img);
    let err = open_err(&img);
    assert!(
        matches!(
            err,
            OpenError::SectionSize {
                kind: SectionKind::EdgeSweep,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn missing_section_and_unknown_sections() {
    // A required kind renamed to an unknown code: the reader skips the unknown
    // section, then misses the required one.
    let mut img = good_image();
    let (pos, mut e) = entry_pos(&img, SectionKind::ToolBall);
    e.kind = 999;
    set_entry(&mut img, pos, &e);
    reseal(&mut img);
    assert!(matches!(
        open_err(&img),
        OpenError::SectionMissing(SectionKind::ToolBall)
    ));
    // The optional meta section renamed: skipped, file opens, one unknown section.
    let mut img = good_image();
    let (pos, mut e) = entry_pos(&img, SectionKind::MetaJson);
    e.kind = 999;
    set_entry(&mut img, pos, &e);
    reseal(&mut img);
    let f = open_img(&img, ReadOptions::default()).unwrap();
    assert_eq!(f.unknown_sections(), 1);
    assert_eq!(f.meta_json(), None);
}

#[test]
fn duplicate_section() {
    let mut img = good_image();
    let (_, w) = entry_pos(&img, SectionKind::Weights);
    let (pos, mut e) = entry_pos(&img, SectionKind::KdPoints);
    e.kind = SectionKind::Weights.code();
    let _ = w;
    set_entry(&mut img, pos, &e);
    reseal(&mut img);
    assert!(matches!(
        open_err(&img),
        OpenError::SectionDuplicate(SectionKind::Weights)
    ));
}

fn poke_f32(kind: SectionKind, index: usize, v: f32) -> OpenError {
    let mut img = good_image();
    let (_, e) = entry_pos(&img, kind);
    let at = e.offset as usize + 4 * index;
    img[at..at + 4].copy_from_slice(&v.to_le_bytes());
    reseal(&mut img);
    open_err(&img)
}

#[test]
fn nan_and_inf_values() {
    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let e = poke_f32(SectionKind::Weights, 13, v);
        assert!(
            matches!(
                e,
                OpenError::NonFinite {
                    section: SectionKind::Weights,
                    index: 2
                }
            ),
            "{e}"
        );
    }
    let e = poke_f32(SectionKind::EdgeSweep, 3, f32::NAN);
    assert!(
        matches!(
            e,
            OpenError::NonFinite {
                section: SectionKind::EdgeSweep,
                ..
            }
        ),
        "{e}"
    );
    let e = poke_f32(SectionKind::EdgeLength, 0, f32::INFINITY);
    assert!(
        matches!(
            e,
            OpenError::NonFinite {
                section: SectionKind::EdgeLength,
                ..
            }
        ),
        "{e}"
    );
    let e = poke_f32(SectionKind::ToolBall, 3, -1.0);
    assert!(
        matches!(
            e,
            OpenError::Negative {
                section: SectionKind::ToolBall,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn kd_tree_defects() {
    // Repeated permutation entry.
    let mut img = good_image();
    let (_, p) = entry_pos(&img, SectionKind::KdPerm);
    let v = get_u32(&img, p.offset as usize);
    put_u32(&mut img, p.offset as usize + 4, v);
    reseal(&mut img);
    assert!(matches!(open_err(&img), OpenError::KdTree(_)));
    // Split dimension out of range.
    let mut img = good_image();
    let (_, s) = entry_pos(&img, SectionKind::KdSplit);
    img[s.offset as usize + 60] = 200;
    reseal(&mut img);
    assert!(matches!(open_err(&img), OpenError::KdTree(_)));
    // A kd point that differs from its neuron's weights.
    let e = poke_f32(SectionKind::KdPoints, 7, 123.0);
    assert!(matches!(e, OpenError::KdTree(_)), "{e}");
}

#[test]
fn dof_mismatch() {
    let img = good_image();
    let e = open_img(
        &img,
        ReadOptions {
            expect_dof: Some(7),
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            OpenError::DofMismatch {
                file: 6,
                expected: 7
            }
        ),
        "{e}"
    );
}

#[test]
fn missing_file_is_an_io_error() {
    let e = GraphFile::open("/nonexistent/dir/x.sonn").unwrap_err();
    assert!(matches!(e, OpenError::Io { op: "open", .. }));
}

/// A label-hop-walk step that does not go one hop closer to the same hub, or
/// a hub's own entry that walks elsewhere, is refused; without the section
/// (an older file) the labels still open.
#[test]
fn label_walk_defects() {
    let img = good_image();
    let (_, w) = entry_pos(&img, SectionKind::LabelHopWalk);
    let (_, ent) = entry_pos(&img, SectionKind::LabelHopEntries);
    let entry = |img: &[u8], i: usize| {
        let at = ent.offset as usize + 8 * i;
        (
            get_u32(img, at),
            u16::from_le_bytes([img[at + 4], img[at + 5]]),
        )
    };
    // First entries of each kind: a hub's own (distance 0) and another.
    let own = (0..ent.count as usize)
        .find(|&i| entry(&img, i).1 == 0)
        .unwrap();
    let other = (0..ent.count as usize)
        .find(|&i| entry(&img, i).1 > 0)
        .unwrap();
    for (i, field, v) in [
        (own, 0, own as u32 + 1),
        (other, 0, other as u32),
        (other, 1, 0),
    ] {
        let mut bad = img.clone();
        let at = w.offset as usize + 8 * i + 4 * field;
        let v = if field == 1 && get_u32(&bad, at) == v {
            1
        } else {
            v
        };
        put_u32(&mut bad, at, v);
        reseal(&mut bad);
        let err = open_err(&bad);
        assert!(
            matches!(err, OpenError::Labels { reason } if reason.contains("walk")),
            "entry {i} field {field}: {err}"
        );
    }
    // Without the section (its kind renamed to one this build does not know).
    let mut old = img.clone();
    let (pos, mut e) = entry_pos(&old, SectionKind::LabelHopWalk);
    e.kind = 9_999;
    set_entry(&mut old, pos, &e);
    reseal(&mut old);
    let f = open_img(&old, ReadOptions::default()).expect("a file without the walk opens");
    assert!(f.labels().expect("hop labels").walk.is_empty());
}

#[test]
fn self_loop() {
    let mut img = good_image();
    // A neuron with a neighbour: its first neighbour becomes itself.
    let (i, s) = neighbour_list(&img, 1);
    put_u32(&mut img, s, i as u32);
    reseal(&mut img);
    let err = open_err(&img);
    assert!(
        matches!(err, OpenError::SelfLoop { neuron } if neuron == i),
        "{err}"
    );
}

#[test]
fn meta_json_not_utf8() {
    let mut img = good_image();
    let (_, m) = entry_pos(&img, SectionKind::MetaJson);
    assert!(m.len > 0, "the test image stores JSON metadata");
    img[m.offset as usize] = 0xff;
    reseal(&mut img);
    let err = open_err(&img);
    assert!(matches!(err, OpenError::MetaNotUtf8), "{err}");
}

/// The test graph exported for the real UR3 against the table and barrier:
/// an image with the whole-arm sections.
fn arm_image() -> Vec<u8> {
    let meta = sonnplan::graph::file::GraphMeta::default();
    let g = support::graph_file::synth_graph(60, 2, 11);
    let opts = sonnplan::plan::export::WriteOptions::default();
    sonnplan::plan::export::build_image(&g, &meta, &sonnplan::robot::Robot::ur3(), &opts)
        .unwrap()
        .0
}

#[test]
fn arm_section_defects() {
    let img = arm_image();
    let f = open_img(&img, ReadOptions::default()).expect("the unmutated arm image opens");
    assert!(f.arm_info().is_some(), "the image has whole-arm sections");
    drop(f);
    let (_, info) = entry_pos(&img, SectionKind::ArmInfo);
    let (_, boxes) = entry_pos(&img, SectionKind::EdgeArmBox);
    let (_, free) = entry_pos(&img, SectionKind::EdgeArmFree);
    let (info, boxes, free) = (
        info.offset as usize,
        boxes.offset as usize,
        free.offset as usize,
    );
    let put_f32 = |img: &mut [u8], at: usize, v: f32| put_u32(img, at, v.to_bits());
    type Edit = Box<dyn Fn(&mut Vec<u8>)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("0 or 1", Box::new(move |m| m[free] = 2)),
        ("n_blocked", Box::new(move |m| m[free] = 1 - m[free])),
        (
            "min > max",
            // x-min of the first box above its x-max.
            Box::new(move |m| {
                let hi = f32::from_bits(get_u32(m, boxes + 12));
                put_f32(m, boxes, hi + 1.0)
            }),
        ),
        ("NaN", Box::new(move |m| put_f32(m, boxes + 4, f32::NAN))),
        ("margin", Box::new(move |m| put_f32(m, info + 36, -0.01))),
        (
            "one box per edge",
            Box::new(move |m| put_u32(m, info + 32, 0)),
        ),
        (
            "only some",
            // The flags' entry renamed to a kind this build does not know.
            Box::new(|m| {
                let (pos, mut e) = entry_pos(m, SectionKind::EdgeArmFree);
                e.kind = 9_999;
                set_entry(m, pos, &e);
            }),
        ),
    ];
    for (what, edit) in cases {
        let mut bad = img.clone();
        edit(&mut bad);
        reseal(&mut bad);
        let err = open_err(&bad);
        assert!(
            matches!(&err, OpenError::ArmSections { reason } if reason.contains(what)),
            "{what}: {err}"
        );
    }
}

/// What `open_guarded` refuses before reading: not a regular file, writable
/// by others, longer than the limit.
#[test]
fn guarded_open_refusals() {
    use sonnplan::graph::file::OpenPolicy;
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.sonn");
    let img = good_image();
    std::fs::write(&p, &img).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
    let open = |path: &std::path::Path, policy| {
        GraphFile::open_guarded(path, ReadOptions::default(), policy)
    };
    open(&p, OpenPolicy::default()).expect("the file itself opens");

    let e = open(dir.path(), OpenPolicy::default()).unwrap_err();
    assert!(
        matches!(e, OpenError::NotRegular { kind: "directory" }),
        "{e}"
    );
    let link = dir.path().join("link.sonn");
    std::os::unix::fs::symlink(&p, &link).unwrap();
    let no_follow = OpenPolicy {
        no_follow: true,
        ..OpenPolicy::default()
    };
    let e = open(&link, no_follow).unwrap_err();
    assert!(
        matches!(
            e,
            OpenError::NotRegular {
                kind: "symbolic link"
            }
        ),
        "{e}"
    );

    let max = OpenPolicy {
        max_len: Some(img.len() as u64 - 1),
        ..OpenPolicy::default()
    };
    let e = open(&p, max).unwrap_err();
    assert!(
        matches!(e, OpenError::TooLarge { len, .. } if len == img.len() as u64),
        "{e}"
    );

    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o602)).unwrap();
    let e = open(&p, OpenPolicy::default()).unwrap_err();
    assert!(
        matches!(&e, OpenError::Untrusted { why, .. } if why.contains("others")),
        "{e}"
    );
}
