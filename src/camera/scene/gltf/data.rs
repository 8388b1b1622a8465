//! A glTF file's bytes: its buffers (the GLB's BIN chunk, a `data:` URI or a file beside it), its images,
//! and its accessors checked against them before anything is read, so that a malformed file is refused
//! with a message and never reaches a slice out of range.

use std::path::{Path, PathBuf};

use ::gltf::accessor::{DataType, Dimensions};
use base64::Engine;

use crate::camera::scene::types::FileReader;

/// The bytes a URI names: a `data:` URI's payload (base64 or percent-encoded), or the file at the URI
/// relative to `dir` (percent-decoded, as RFC 3986 writes paths).
pub fn uri_bytes(uri: &str, dir: &Path, read: &FileReader) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, payload) = rest
            .split_once(',')
            .ok_or_else(|| "a data: URI without a comma".to_string())?;
        return if header.ends_with(";base64") {
            base64::engine::general_purpose::STANDARD
                .decode(payload.trim())
                .map_err(|e| format!("a data: URI that is not base64 ({e})"))
        } else {
            Ok(percent_encoding::percent_decode_str(payload).collect())
        };
    }
    if uri.contains("://") {
        return Err(format!(
            "URI {uri:?}: only data: URIs and relative file paths are read"
        ));
    }
    let name = percent_encoding::percent_decode_str(uri).decode_utf8_lossy();
    let path: PathBuf = dir.join(name.as_ref());
    read(&path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Every buffer's bytes, in index order; each at least as long as its `byteLength`.
pub fn buffers(
    document: &::gltf::Document,
    blob: Option<&[u8]>,
    dir: &Path,
    read: &FileReader,
) -> Result<Vec<Vec<u8>>, String> {
    let mut out = Vec::new();
    for buffer in document.buffers() {
        let i = buffer.index();
        let bytes = match buffer.source() {
            ::gltf::buffer::Source::Bin => blob
                .map(<[u8]>::to_vec)
                .ok_or_else(|| format!("buffer {i}: the file has no binary chunk to hold it"))?,
            ::gltf::buffer::Source::Uri(uri) => {
                uri_bytes(uri, dir, read).map_err(|e| format!("buffer {i}: {e}"))?
            }
        };
        if bytes.len() < buffer.length() {
            return Err(format!(
                "buffer {i}: {} bytes, but its byteLength is {}",
                bytes.len(),
                buffer.length()
            ));
        }
        out.push(bytes);
    }
    Ok(out)
}

/// The bytes of buffer view `view`, checked to lie within its buffer.
pub fn view_bytes<'a>(
    view: &::gltf::buffer::View,
    buffers: &'a [Vec<u8>],
) -> Result<&'a [u8], String> {
    let data = buffers
        .get(view.buffer().index())
        .ok_or_else(|| format!("bufferView {}: no such buffer", view.index()))?;
    let end = view.offset().checked_add(view.length());
    end.and_then(|end| data.get(view.offset()..end))
        .ok_or_else(|| {
            format!(
                "bufferView {}: bytes {}..+{} lie outside buffer {} of {} bytes",
                view.index(),
                view.offset(),
                view.length(),
                view.buffer().index(),
                data.len()
            )
        })
}

/// What an attribute's accessor may be: its dimensions and component types.
pub struct Expect {
    /// The attribute, for messages ("POSITION").
    pub what: &'static str,
    /// Allowed dimensions.
    pub dimensions: Dimensions,
    /// Allowed component types.
    pub types: &'static [DataType],
}

/// Checks that `accessor` is of the expected kind, dense, and lies within its view and buffer; returns
/// its element count.
pub fn check_accessor(
    accessor: &::gltf::Accessor,
    expect: &Expect,
    buffers: &[Vec<u8>],
) -> Result<usize, String> {
    let i = accessor.index();
    let name = |t: DataType| format!("{t:?}").to_lowercase();
    if accessor.dimensions() != expect.dimensions || !expect.types.contains(&accessor.data_type()) {
        let allowed: Vec<String> = expect.types.iter().map(|&t| name(t)).collect();
        return Err(format!(
            "accessor {i} ({}): {:?} of {}, allowed {:?} of {}",
            expect.what,
            accessor.dimensions(),
            name(accessor.data_type()),
            expect.dimensions,
            allowed.join(" or ")
        ));
    }
    if accessor.sparse().is_some() {
        return Err(format!(
            "accessor {i} ({}): sparse accessors are not supported",
            expect.what
        ));
    }
    let count = accessor.count();
    if count == 0 {
        return Ok(0);
    }
    let view = accessor
        .view()
        .ok_or_else(|| format!("accessor {i} ({}): no bufferView", expect.what))?;
    let bytes = view_bytes(&view, buffers)?;
    let element = accessor.size();
    let stride = view.stride().unwrap_or(element);
    if stride < element {
        return Err(format!(
            "accessor {i}: byteStride {stride} is under its element's {element} bytes"
        ));
    }
    let end = (count - 1)
        .checked_mul(stride)
        .and_then(|n| n.checked_add(accessor.offset()))
        .and_then(|n| n.checked_add(element));
    match end {
        Some(end) if end <= bytes.len() => Ok(count),
        _ => Err(format!(
            "accessor {i} ({}): {count} elements from byte {} overrun bufferView {} of {} bytes",
            expect.what,
            accessor.offset(),
            view.index(),
            bytes.len()
        )),
    }
}

/// The encoded bytes of an image: from its buffer view or its URI.
pub fn image_bytes(
    image: &::gltf::Image,
    buffers: &[Vec<u8>],
    dir: &Path,
    read: &FileReader,
) -> Result<Vec<u8>, String> {
    match image.source() {
        ::gltf::image::Source::View { view, .. } => view_bytes(&view, buffers).map(<[u8]>::to_vec),
        ::gltf::image::Source::Uri { uri, .. } => uri_bytes(uri, dir, read),
    }
}
