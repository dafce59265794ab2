//! Every file curvbake reads or writes goes through here: regular files only, sizes known
//! before reading, containment by real path, file identity, and all-or-nothing writes.
//!
//! Reading ([`open_regular`], [`read_regular`], [`contained`]): a path is opened without
//! blocking (`O_NONBLOCK`, so a FIFO cannot hang the open) and refused unless the opened handle
//! is a regular file; its size (from the handle, not the path) bounds what is read. Relative
//! URIs are resolved to their real path (symlinks followed) before the folder check.
//!
//! Writing ([`Transaction`]): each file is first written to a temporary file created
//! exclusively (`O_CREAT | O_EXCL`, random name, so a planted file or symlink is never written
//! through) in its destination folder; [`Transaction::commit`] then moves them into place in
//! order, and undoes every step already taken if a later one fails (a replaced file is restored
//! from a hard-link backup, a new file removed), so a failed write leaves nothing new behind.

use crate::{bail, Context, Result};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// What a file system object is, for messages ("a FIFO", "a directory", ...).
fn kind_name(ft: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_dir() {
        "a directory"
    } else if ft.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

/// Opens `path` for reading if it is a regular file; returns the handle and its size.
///
/// The open does not block (a FIFO or device is opened non-blocking and then refused from the
/// handle's own metadata, so there is no window between the check and the read). Errors say
/// what the path is ("is a FIFO, not a regular file").
pub fn open_regular(path: &Path) -> Result<(File, u64)> {
    let mut o = OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_NONBLOCK);
    }
    let f = o
        .open(path)
        .with_context(|| format!("cannot read '{}'", path.display()))?;
    let meta = f
        .metadata()
        .with_context(|| format!("cannot read '{}'", path.display()))?;
    if !meta.is_file() {
        bail!(
            "'{}' is {}, not a regular file; refusing to read it",
            path.display(),
            kind_name(&meta.file_type())
        );
    }
    Ok((f, meta.len()))
}

/// Reads a whole regular file of at most `max` bytes (see [`open_regular`]).
///
/// The size is checked before anything is allocated; a file that grows while being read is
/// read only up to the size it had when opened.
pub fn read_regular(path: &Path, max: u64) -> Result<Vec<u8>> {
    let (f, len) = open_regular(path)?;
    if len > max {
        crate::bail_limit!(
            "'{}' is {len} bytes, more than the {max} bytes allowed here",
            path.display()
        );
    }
    read_exact_len(f, len, path)
}

/// Reads exactly `len` bytes from the start of `f` (one allocation of `len`).
pub fn read_exact_len(f: File, len: u64, path: &Path) -> Result<Vec<u8>> {
    let len_usize = usize::try_from(len)
        .map_err(|_| crate::Error::resource_limit("file too large for this machine"))?;
    let mut data = Vec::new();
    data.try_reserve_exact(len_usize).map_err(|_| {
        crate::Error::resource_limit(format!(
            "cannot allocate {len} bytes to read '{}'",
            path.display()
        ))
    })?;
    f.take(len)
        .read_to_end(&mut data)
        .with_context(|| format!("cannot read '{}'", path.display()))?;
    if data.len() as u64 != len {
        crate::bail_io!(
            "'{}' ended after {} of {len} bytes (changed while reading?)",
            path.display(),
            data.len()
        );
    }
    Ok(data)
}

/// Resolves `rel` against `base` and, unless `allow_external`, requires the real path (every
/// symlink followed) to lie inside the real path of `base`.
///
/// A path that does not exist is returned unresolved (reading it then fails with a clear
/// error). Returns the path to open: the real path when it was checked.
pub fn contained(base: &Path, rel: &Path, allow_external: bool) -> Result<PathBuf> {
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let joined = if rel.is_absolute() {
        rel.to_path_buf()
    } else {
        base.join(rel)
    };
    if allow_external {
        return Ok(joined);
    }
    let Ok(real) = joined.canonicalize() else {
        return Ok(joined);
    };
    let real_base = base
        .canonicalize()
        .with_context(|| format!("cannot resolve folder '{}'", base.display()))?;
    if !real.starts_with(&real_base) {
        bail!(
            "'{}' resolves to '{}', outside the asset's folder (through a symbolic link); \
             pass --allow-external-uris to read it",
            rel.display(),
            real.display()
        );
    }
    Ok(real)
}

/// The identity of a file for "is this the same file?" checks: device and inode for an
/// existing file (so hard links, symlinks and `./` spellings all compare equal), the real
/// path of its folder plus its name for a file that does not exist yet.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum FileId {
    /// An existing file: its device and inode numbers.
    Inode(u64, u64),
    /// A file not yet created: its folder's real path joined with its name.
    Path(PathBuf),
}

impl FileId {
    /// Identity of `path`; an error when even its folder cannot be resolved.
    pub fn of(path: &Path) -> Result<FileId> {
        if let Ok(meta) = std::fs::metadata(path) {
            #[cfg(unix)]
            {
                use std::os::unix::fs::MetadataExt;
                return Ok(FileId::Inode(meta.dev(), meta.ino()));
            }
            #[cfg(not(unix))]
            {
                let _ = meta;
                if let Ok(c) = path.canonicalize() {
                    return Ok(FileId::Path(c));
                }
            }
        }
        // The nearest existing ancestor's real path plus the rest (folders a write would
        // create do not exist yet either).
        let mut rest = Vec::new();
        let mut d = path;
        loop {
            let name = d.file_name().ok_or_else(|| {
                crate::Error::new(format!("'{}' has no file name", path.display()))
            })?;
            rest.push(name.to_os_string());
            d = parent_dir(d);
            if let Ok(real) = d.canonicalize() {
                let mut p = real;
                p.extend(rest.iter().rev());
                return Ok(FileId::Path(p));
            }
        }
    }
}

/// The folder a path is in (`.` for a bare file name).
pub fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// True when the two regular files have the same bytes (compared streaming, sizes first).
pub fn same_content(a: &Path, b: &Path) -> Result<bool> {
    let (fa, la) = open_regular(a)?;
    let (fb, lb) = open_regular(b)?;
    if la != lb {
        return Ok(false);
    }
    let (mut ra, mut rb) = (std::io::BufReader::new(fa), std::io::BufReader::new(fb));
    let (mut xa, mut xb) = (vec![0u8; 1 << 16], vec![0u8; 1 << 16]);
    loop {
        let n = ra.read(&mut xa).context("comparing files")?;
        if n == 0 {
            return Ok(true);
        }
        rb.read_exact(&mut xb[..n]).context("comparing files")?;
        if xa[..n] != xb[..n] {
            return Ok(false);
        }
    }
}

/// How a staged file may meet an existing destination.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Replace whatever regular file is there (restored if the transaction fails).
    Replace,
    /// The destination must not exist, or must already hold exactly these bytes (then it is
    /// left untouched). Never replaces anything.
    NewOrIdentical,
}

struct Staged {
    dst: PathBuf,
    tmp: tempfile::NamedTempFile,
    mode: Mode,
}

/// An exclusive advisory lock on a folder (`flock`), held until dropped: curvbake processes
/// committing into one folder take turns, so what each one replaced is exactly what it reads
/// back. `None` where the file system cannot lock (then commits are unordered, as before).
pub fn lock_folder(dir: &Path) -> Option<File> {
    let f = File::open(dir).ok()?;
    #[cfg(unix)]
    {
        use std::os::unix::io::AsRawFd;
        // SAFETY: flock on a descriptor this function owns; it blocks until granted.
        if unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX) } != 0 {
            return None;
        }
    }
    Some(f)
}

/// A set of files written all-or-nothing; see the module docs. Dropping an uncommitted
/// transaction removes its temporary files and the folders it created.
#[derive(Default)]
pub struct Transaction {
    staged: Vec<Staged>,
    created_dirs: Vec<PathBuf>,
}

/// What commit did to one destination, for undoing it.
enum Undo {
    Remove(PathBuf),
    Restore(tempfile::TempPath, PathBuf),
    Nothing,
}

impl Transaction {
    /// An empty transaction: nothing staged.
    pub fn new() -> Transaction {
        Transaction::default()
    }

    /// Destinations staged so far, in commit order.
    pub fn destinations(&self) -> impl Iterator<Item = &Path> {
        self.staged.iter().map(|s| s.dst.as_path())
    }

    /// Creates `dir` and its missing parents, remembering them for removal on failure.
    /// `dir` must not leave `root` (checked on real paths, so a symlinked folder cannot lead
    /// the write elsewhere).
    pub fn create_dir_in(&mut self, root: &Path, dir: &Path) -> Result<()> {
        let mut missing = Vec::new();
        let mut d = dir;
        while !d.exists() {
            missing.push(d.to_path_buf());
            match d.parent() {
                Some(p) if !p.as_os_str().is_empty() => d = p,
                _ => break,
            }
        }
        for m in missing.iter().rev() {
            std::fs::create_dir(m).with_context(|| format!("cannot create '{}'", m.display()))?;
            self.created_dirs.push(m.clone());
        }
        let (real, real_root) = (dir.canonicalize()?, root.canonicalize()?);
        if !real.starts_with(&real_root) {
            bail!(
                "'{}' resolves to '{}', outside the output folder; not writing there",
                dir.display(),
                real.display()
            );
        }
        Ok(())
    }

    /// Stages `dst`, filled by `fill` writing into an exclusively created temporary file in
    /// `dst`'s folder (which must exist).
    pub fn stage(
        &mut self,
        dst: &Path,
        mode: Mode,
        fill: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        let dir = parent_dir(dst);
        let name = dst
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let prefix = format!(".{name}.");
        let mut b = tempfile::Builder::new();
        b.prefix(&prefix).suffix(".curvbake.tmp");
        #[cfg(unix)]
        {
            // Mode 0666 before the umask, as for any file the user creates (tempfile's
            // default 0600 would hide the output from the user's other tools).
            use std::os::unix::fs::PermissionsExt;
            b.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = b
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file in '{}'", dir.display()))?;
        let mut w = BufWriter::with_capacity(1 << 20, tmp.as_file());
        fill(&mut w)?;
        w.flush()
            .with_context(|| format!("cannot write '{}'", tmp.path().display()))?;
        drop(w);
        self.staged.push(Staged {
            dst: dst.to_path_buf(),
            tmp,
            mode,
        });
        Ok(())
    }

    /// Stages `dst` with `data`.
    pub fn stage_bytes(&mut self, dst: &Path, mode: Mode, data: &[u8]) -> Result<()> {
        let tmp_dir = parent_dir(dst).to_path_buf();
        self.stage(dst, mode, |w| {
            w.write_all(data).with_context(|| {
                format!("cannot write a temporary file in '{}'", tmp_dir.display())
            })
        })
    }

    /// Stages a streamed copy of the regular file `src` (never more than its size when opened).
    pub fn stage_copy(&mut self, dst: &Path, mode: Mode, src: &Path) -> Result<()> {
        let (f, len) = open_regular(src)?;
        self.stage(dst, mode, |w| {
            let n = std::io::copy(&mut f.take(len), w)
                .with_context(|| format!("cannot copy '{}'", src.display()))?;
            if n != len {
                bail!(
                    "'{}' ended after {n} of {len} bytes while copying",
                    src.display()
                );
            }
            Ok(())
        })
    }

    /// Moves every staged file into place, in staging order. On any failure, every step
    /// already taken is undone (replaced files restored, new files removed, created folders
    /// removed) and the error returned.
    pub fn commit(self) -> Result<()> {
        self.commit_keeping_replaced().map(drop)
    }

    /// [`Transaction::commit`], returning for each destination it replaced (dst, a hard-link
    /// backup of the file that was there), so the caller can read what it replaced; the
    /// backups are removed when the list is dropped. A file system without hard links gives
    /// no backup.
    pub fn commit_keeping_replaced(mut self) -> Result<Vec<(PathBuf, tempfile::TempPath)>> {
        let staged = std::mem::take(&mut self.staged);
        let mut undo: Vec<Undo> = Vec::new();
        let mut result = Ok(());
        for s in staged {
            match place(s) {
                Ok(u) => undo.push(u),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        if result.is_err() {
            for u in undo.into_iter().rev() {
                match u {
                    Undo::Remove(p) => {
                        let _ = std::fs::remove_file(p);
                    }
                    Undo::Restore(backup, dst) => {
                        let _ = backup.persist(&dst);
                    }
                    Undo::Nothing => {}
                }
            }
            return result.map(|_| Vec::new()); // Drop removes the created folders.
        }
        self.created_dirs.clear();
        Ok(undo
            .into_iter()
            .filter_map(|u| match u {
                Undo::Restore(backup, dst) => Some((dst, backup)),
                _ => None,
            })
            .collect())
    }
}

impl Drop for Transaction {
    fn drop(&mut self) {
        self.staged.clear(); // removes the temporary files
        for d in self.created_dirs.iter().rev() {
            let _ = std::fs::remove_dir(d);
        }
    }
}

/// Moves one staged file into place; returns how to undo it.
fn place(s: Staged) -> Result<Undo> {
    let Staged { dst, tmp, mode } = s;
    match mode {
        Mode::NewOrIdentical => match tmp.persist_noclobber(&dst) {
            Ok(_) => Ok(Undo::Remove(dst)),
            Err(e) if e.error.kind() == std::io::ErrorKind::AlreadyExists => {
                if same_content(e.file.path(), &dst)? {
                    Ok(Undo::Nothing)
                } else {
                    bail!(
                        "'{}' exists with different content; not overwriting",
                        dst.display()
                    )
                }
            }
            Err(e) => crate::bail_io!("cannot create '{}': {}", dst.display(), e.error),
        },
        Mode::Replace => {
            // None: nothing was there; Some(None): replaced without a backup.
            let backup = match std::fs::symlink_metadata(&dst) {
                Err(_) => None,
                Ok(m) if m.is_dir() => {
                    bail!("'{}' is a directory; not replacing it", dst.display())
                }
                Ok(_) => {
                    let dir = parent_dir(&dst);
                    // A hard link keeps the old file for a rollback; a file system without
                    // hard links gets no backup (the rename is still atomic).
                    Some(
                        tempfile::Builder::new()
                            .prefix(".curvbake-backup.")
                            .suffix(".tmp")
                            .make_in(dir, |p| std::fs::hard_link(&dst, p))
                            .ok()
                            .map(|f| f.into_temp_path()),
                    )
                }
            };
            tmp.persist(&dst).map_err(|e| {
                crate::Error::io(format!(
                    "cannot rename into '{}': {}",
                    dst.display(),
                    e.error
                ))
            })?;
            Ok(match backup {
                Some(Some(b)) => Undo::Restore(b, dst),
                Some(None) => Undo::Nothing,
                None => Undo::Remove(dst),
            })
        }
    }
}

/// The one check of every path a command writes, made before any work: an output never lands
/// on an input, a file an input references, or another output of the same run, and its
/// folder must exist. Identities are [`FileId`]s, so other spellings and links compare equal.
#[derive(Debug, Default)]
pub struct OutputGuard {
    protected: Vec<(FileId, String)>,
    outputs: Vec<(FileId, String)>,
}

impl OutputGuard {
    /// A guard protecting `inputs` (each described as `what`, e.g. "the input").
    pub fn new<'a>(inputs: impl IntoIterator<Item = (&'a Path, &'a str)>) -> OutputGuard {
        let mut g = OutputGuard::default();
        for (p, what) in inputs {
            g.protect(p, what);
        }
        g
    }

    /// Protects `path` (a file that does not resolve cannot be written over either).
    pub fn protect(&mut self, path: &Path, what: &str) {
        if let Ok(id) = FileId::of(path) {
            self.protected
                .push((id, format!("{what} '{}'", path.display())));
        }
    }

    /// Whether `path` is a protected file.
    pub fn is_protected(&self, path: &Path) -> bool {
        FileId::of(path).is_ok_and(|id| self.protected.iter().any(|(p, _)| *p == id))
    }

    /// Records `path` as an output (`what`: the flag or role naming it in errors): its folder
    /// exists, it is not a folder, not protected, and not an output claimed before.
    pub fn claim(&mut self, path: &Path, what: &str) -> Result<()> {
        let label = || format!("{what} {}", path.display());
        let dir = parent_dir(path);
        if !dir.is_dir() {
            crate::bail_io!("{}: folder '{}' does not exist", label(), dir.display());
        }
        if path.is_dir() {
            crate::bail_usage!("{}: is a folder", label());
        }
        let id = FileId::of(path).with_context(label)?;
        if let Some((_, p)) = self.protected.iter().find(|(p, _)| *p == id) {
            crate::bail_usage!("{}: is {p}; refusing to overwrite it", label());
        }
        if let Some((_, o)) = self.outputs.iter().find(|(o, _)| *o == id) {
            crate::bail_usage!("{}: is the same file as {o}; refusing", label());
        }
        self.outputs.push((id, label()));
        Ok(())
    }
}
