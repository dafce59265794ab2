//! OBJ text -> statements, in parallel over line ranges.
//!
//! The byte buffer is cut at newlines into one range per task; each range is parsed on its
//! own (numbers, face corners, and the structural statements `o`/`g`/`usemtl`/`mtllib`/`s` as
//! events carrying the element counts at their line), and [`parse`] concatenates the ranges in
//! file order, so the result is the same for any thread count. Relative (negative) face indices
//! are resolved against the counts at their line once the ranges before are known.
//!
//! The grammar and its quirks are tobj 4's (which this replaces, being single-threaded and
//! allocating per line; today's outputs depend on its reading): whitespace is Unicode white
//! space, `#` starts a comment only as a word of its own, `v x y z w` divides by `w`, a
//! face corner is `v`, `v/vt`, `v//vn` or `v/vt/vn` with 1-based or negative indices (0 and one
//! past the start mean "none"), `p` lines are ignored. Unlike tobj, bytes that are not UTF-8
//! are read lossily (comments and names are bytes), and a line ending in `\` continues on the
//! next.

use memchr::memchr;
use rayon::prelude::*;
use std::borrow::Cow;

/// A face corner's index naming no element (empty, `0`, or one before the first).
pub(super) const MISSING: u32 = u32::MAX;
/// A face corner's index that is out of range whatever the counts (before the first, or huge).
pub(super) const BAD: u32 = u32::MAX - 1;

/// What went wrong on a line (the wording of tobj's errors, which users have seen).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum LineError {
    Position,
    ScalingByZero,
    Color,
    Normal,
    Texcoord,
    Face,
    Material,
}

impl std::fmt::Display for LineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LineError::Position => "position parse error",
            LineError::ScalingByZero => "scaling (w) by zero",
            LineError::Color => "color parse error (too many or too few components)",
            LineError::Normal => "normal parse error",
            LineError::Texcoord => "texcoord parse error",
            LineError::Face => "face parse error",
            LineError::Material => "material parse error",
        })
    }
}

/// One `f` or `l` statement.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Face {
    /// Corners (consecutive in [`Parsed::corners`]).
    pub arity: u32,
    /// The `s` smoothing group in force (0 = off, also before any `s`).
    pub group: u32,
    /// Every corner names a texcoord (`v/vt`, `v/vt/vn`).
    pub uv: bool,
    /// Every corner names a normal (`v//vn`, `v/vt/vn`).
    pub normal: bool,
    /// An `l` statement: a polyline, never a face.
    pub line: bool,
}

/// A structural statement.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum EventKind {
    /// `o` or `g` with its name ("unnamed_object" when empty).
    Name(String),
    /// `usemtl` with its (non-empty) material name.
    Usemtl(String),
    /// `mtllib` with its path as written.
    Mtllib(String),
    /// `s` with its group (0 for `off` and anything unparsable).
    Smooth(u32),
}

/// A structural statement where it happened.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Event {
    pub kind: EventKind,
    /// Faces before it.
    pub face: usize,
    /// 1-based line.
    pub line: usize,
    /// Positions, texcoords, normals and colour floats defined before it.
    pub counts: Counts,
}

/// Element counts at some line: positions, texcoords, normals, colour floats.
pub(super) type Counts = [usize; 4];

/// The whole file's statements, in file order.
#[derive(Debug, Default)]
pub(super) struct Parsed {
    /// x y z per `v` (divided by w).
    pub positions: Vec<f32>,
    /// r g b per coloured `v` (tobj's one list: a `v` with unreadable colours adds fewer).
    pub colors: Vec<f32>,
    /// u v per `vt`.
    pub texcoords: Vec<f32>,
    /// x y z per `vn`.
    pub normals: Vec<f32>,
    /// (v, vt, vn) 0-based per face corner; [`MISSING`] or [`BAD`] otherwise.
    pub corners: Vec<[u32; 3]>,
    pub faces: Vec<Face>,
    pub events: Vec<Event>,
    /// `v` lines, and those with six numbers (x y z r g b).
    pub v_lines: usize,
    pub v_colored: usize,
    /// Any `s` statement.
    pub has_groups: bool,
    /// The first bad line, where parsing stopped (1-based).
    pub error: Option<(usize, LineError)>,
    /// The line an object ends on at the end of the file (tobj's count, for messages).
    pub last_line: usize,
}

impl Parsed {
    pub fn counts(&self) -> Counts {
        [
            self.positions.len() / 3,
            self.texcoords.len() / 2,
            self.normals.len() / 3,
            self.colors.len(),
        ]
    }
}

/// Bytes per parallel range below which a file is not split.
const MIN_RANGE: usize = 256 << 10;

/// Parses OBJ bytes (without a byte order mark). Never fails: the first bad line is recorded
/// in [`Parsed::error`] and parsing stops there.
pub(super) fn parse(bytes: &[u8]) -> Parsed {
    let tasks = (rayon::current_num_threads() * 4).clamp(1, 256);
    let n = (bytes.len() / MIN_RANGE).clamp(1, tasks);
    let mut cuts = vec![0usize];
    for k in 1..n {
        let at = cut_after(bytes, (bytes.len() * k / n).max(*cuts.last().unwrap()));
        if at < bytes.len() && at > *cuts.last().unwrap() {
            cuts.push(at);
        }
    }
    cuts.push(bytes.len());
    let parts: Vec<Part> = cuts
        .par_windows(2)
        .map(|w| parse_part(&bytes[w[0]..w[1]]))
        .collect();
    merge(parts, bytes)
}

/// The start of the first line at or after `at` that does not continue a previous one.
fn cut_after(bytes: &[u8], mut at: usize) -> usize {
    while at < bytes.len() {
        match memchr(b'\n', &bytes[at..]) {
            None => return bytes.len(),
            Some(i) => {
                let nl = at + i;
                at = nl + 1;
                if !continues(&bytes[..nl]) {
                    return at;
                }
            }
        }
    }
    bytes.len()
}

/// Whether a line (without its `\n`) ends in a continuation backslash.
fn continues(line: &[u8]) -> bool {
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    line.last() == Some(&b'\\')
}

/// One range's statements, with counts and indices local to the range.
#[derive(Default)]
struct Part {
    out: Parsed,
    /// Negative face indices: (corner, slot, range-local count at the line + index).
    relative: Vec<(usize, u8, i64)>,
    /// Faces before the range's first `s` (their group is the one in force before the range).
    faces_before_s: Option<usize>,
    /// Lines in the range.
    lines: usize,
    /// The group of the range's last `s`.
    group: u32,
}

/// Unicode white space among bytes (what `str::split_whitespace` splits ASCII text at).
fn is_ws(b: u8) -> bool {
    b == b' ' || (b'\t'..=b'\r').contains(&b)
}

/// The words of a line (runs of bytes between white space).
fn words(line: &[u8]) -> Words<'_> {
    Words { rest: line }
}

/// Iterator of [`words`]: one pass over the bytes, no per-byte closure.
struct Words<'a> {
    rest: &'a [u8],
}

impl<'a> Iterator for Words<'a> {
    type Item = &'a [u8];

    fn next(&mut self) -> Option<&'a [u8]> {
        let s = self.rest;
        let start = s.iter().position(|&b| !is_ws(b))?;
        let len = s[start..].iter().position(|&b| is_ws(b));
        let end = len.map_or(s.len(), |l| start + l);
        self.rest = &s[end..];
        Some(&s[start..end])
    }
}

fn parse_part(bytes: &[u8]) -> Part {
    let mut r = Part::default();
    let mut pos = 0;
    let mut joined = Vec::new();
    while pos < bytes.len() {
        let first_line = r.lines + 1;
        // A logical line: physical lines joined while they end in `\`.
        let mut end = memchr(b'\n', &bytes[pos..]).map_or(bytes.len(), |i| pos + i);
        r.lines += 1;
        let mut line: &[u8] = &bytes[pos..end];
        if continues(line) {
            joined.clear();
            loop {
                let piece = &bytes[pos..end];
                let piece = piece.strip_suffix(b"\r").unwrap_or(piece);
                if !continues(&bytes[pos..end]) || end >= bytes.len() {
                    joined.extend_from_slice(piece);
                    break;
                }
                joined.extend_from_slice(&piece[..piece.len() - 1]);
                joined.push(b' ');
                pos = end + 1;
                end = memchr(b'\n', &bytes[pos..]).map_or(bytes.len(), |i| pos + i);
                r.lines += 1;
            }
            line = &joined;
        }
        pos = end + 1;
        let result = if line.is_ascii() {
            r.statement(line, None, first_line)
        } else {
            // Lossy UTF-8, with Unicode white space made ASCII so the byte tokenizer splits
            // where tobj did; names are taken from the lossy text itself.
            let text = String::from_utf8_lossy(line);
            let spaced: String = text
                .chars()
                .map(|c| if c.is_whitespace() { ' ' } else { c })
                .collect();
            r.statement(spaced.as_bytes(), Some(&text), first_line)
        };
        if let Err(e) = result {
            r.out.error = Some((first_line, e));
            break;
        }
    }
    r
}

/// ASCII bytes as text.
fn line_str(line: &[u8]) -> &str {
    std::str::from_utf8(line).unwrap_or_default()
}

/// A number as `str::parse::<f32>` reads it (same grammar, same bits).
fn parse_f32(w: &[u8]) -> Option<f32> {
    decimal_f32(w).or_else(|| line_str(w).parse().ok())
}

/// Powers of ten exact in f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The common plain decimals (`[+-]digits[.digits][e[+-]digits]`, at most 19 significant
/// digits, magnitude in 1e-30..1e30) correctly rounded to f32, or None (then `str::parse`
/// decides). m * 10^e with m < 2^53 and |e| <= 22 is one correctly rounded f64 operation on
/// exact operands; rounding that f64 to f32 again is the correct f32 unless it lies exactly
/// halfway between two f32 (any other f32 midpoint between it and the true value would be a
/// nearer f64), and that case is left to `str::parse`.
fn decimal_f32(w: &[u8]) -> Option<f32> {
    match decimal_prefix(w)? {
        (x, n) if n == w.len() => Some(x),
        _ => None,
    }
}

/// [`decimal_f32`] of the decimal at the start of `w` and the bytes it takes, or None where
/// that decimal is not one it reads (its grammar read up to the first byte that cannot
/// continue it: the caller checks what follows).
#[inline]
fn decimal_prefix(w: &[u8]) -> Option<(f32, usize)> {
    let (neg, skip) = match w.first()? {
        b'-' => (true, 1),
        b'+' => (false, 1),
        _ => (false, 0),
    };
    let s = &w[skip..];
    // Leading zeros are not significant; every digit after the first other one is. Past 19
    // significant digits the mantissa may wrap, but the number is then refused anyway.
    let zeros = |mut i: usize| {
        while s.get(i) == Some(&b'0') {
            i += 1;
        }
        i
    };
    let mut m = 0u64;
    let first = zeros(0);
    let mut i = digits(s, first, &mut m);
    if i == 0 {
        return None;
    }
    let mut significant = i - first;
    let mut exp10 = 0i32;
    if s.get(i) == Some(&b'.') {
        let start = i + 1;
        let first = if significant == 0 {
            zeros(start)
        } else {
            start
        };
        i = digits(s, first, &mut m);
        if i == start {
            return None;
        }
        significant += i - first;
        exp10 = 0i32.wrapping_sub((i - start) as i32);
    }
    if significant > 19 {
        return None;
    }
    if matches!(s.get(i), Some(b'e' | b'E')) {
        i += 1;
        let eneg = match s.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        let mut e = 0i32;
        while i < s.len() && s[i].is_ascii_digit() && i - start < 4 {
            e = e * 10 + i32::from(s[i] - b'0');
            i += 1;
        }
        if i == start {
            return None;
        }
        exp10 = exp10.wrapping_add(if eneg { -e } else { e });
    }
    let sign = if neg { -1.0f32 } else { 1.0 };
    if m == 0 {
        return Some((sign * 0.0, skip + i));
    }
    if m >= 1 << 53 || exp10.unsigned_abs() > 22 {
        return None;
    }
    let p = POW10[exp10.unsigned_abs() as usize];
    // m < 2^53: exact as a signed integer, whose conversion is one instruction.
    let m = m as i64 as f64;
    let v = if exp10 < 0 { m / p } else { m * p };
    // f64 keeps 29 bits more than f32: exactly halfway is 1 followed by 28 zeros.
    let halfway = v.to_bits() & ((1 << 29) - 1) == 1 << 28;
    if halfway || !(1e-30..=1e30).contains(&v) {
        return None;
    }
    Some((sign * v as f32, skip + i))
}

/// The run of ASCII digits in `s` from `i` appended to `m` (`m * 10 + d` per digit, wrapping):
/// the index after it.
#[inline]
fn digits(s: &[u8], mut i: usize, m: &mut u64) -> usize {
    let mut acc = *m;
    while let Some(&b) = s.get(i) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        acc = acc.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    *m = acc;
    i
}

/// tobj's `isize::from_str` of an index.
fn parse_index(w: &[u8]) -> Option<i64> {
    let (neg, digits) = match w.first() {
        Some(b'-') => (true, &w[1..]),
        Some(b'+') => (false, &w[1..]),
        _ => (false, w),
    };
    if digits.is_empty() || digits.len() > 18 {
        return line_str(w).parse::<isize>().ok().map(|x| x as i64);
    }
    let mut x = 0i64;
    for &d in digits {
        let v = d.wrapping_sub(b'0');
        if v > 9 {
            return line_str(w).parse::<isize>().ok().map(|x| x as i64);
        }
        x = x * 10 + i64::from(v);
    }
    Some(if neg { -x } else { x })
}

/// A resolved 0-based index (tobj's `(x - 1)` or `(count + x)` as usize) as stored.
fn encode(r: i64) -> u32 {
    match r {
        -1 => MISSING,
        r if r < 0 || r >= i64::from(BAD) => BAD,
        r => r as u32,
    }
}

/// The name after a keyword: tobj drops the line's first character, then trims.
fn name_after_first_char(text: &str) -> String {
    let size = text.chars().next().map_or(0, char::len_utf8);
    let name = text[size..].trim();
    if name.is_empty() {
        "unnamed_object".to_owned()
    } else {
        name.to_owned()
    }
}

/// The text after the line's first space, trimmed (tobj's `mtllib`/`usemtl` argument).
fn after_first_space(text: &str) -> String {
    text.split_once(' ').unwrap_or_default().1.trim().to_owned()
}

impl Part {
    fn counts(&self) -> Counts {
        self.out.counts()
    }

    fn event(&mut self, kind: EventKind, line: usize) {
        let counts = self.counts();
        self.out.events.push(Event {
            kind,
            face: self.out.faces.len(),
            line,
            counts,
        });
    }

    /// Reads one logical line: `line` as bytes to tokenize, `text` for names (None: `line`
    /// is ASCII and is the text).
    fn statement(
        &mut self,
        line: &[u8],
        text: Option<&str>,
        line_no: usize,
    ) -> Result<(), LineError> {
        let text = || text.unwrap_or_else(|| line_str(line));
        let mut w = words(line);
        match w.next() {
            None | Some(b"#") => {}
            Some(b"v") => {
                if !self.plain_position(w.rest) {
                    self.vertex(w)?
                }
            }
            Some(b"vt") => read_floats(&mut w, &mut self.out.texcoords, 2, LineError::Texcoord)?,
            Some(b"vn") => read_floats(&mut w, &mut self.out.normals, 3, LineError::Normal)?,
            Some(b"f") => {
                if !self.plain_face(w.rest) {
                    self.face(w, false)?
                }
            }
            Some(b"l") => self.face(w, true)?,
            Some(b"o") | Some(b"g") => {
                self.event(EventKind::Name(name_after_first_char(text())), line_no)
            }
            Some(b"mtllib") => self.event(EventKind::Mtllib(after_first_space(text())), line_no),
            Some(b"usemtl") => {
                let name = after_first_space(text());
                if name.is_empty() {
                    return Err(LineError::Material);
                }
                self.event(EventKind::Usemtl(name), line_no);
            }
            Some(b"s") => {
                // `s off`, `s 0` and anything unparsable are "off".
                let group = w.next().and_then(|g| line_str(g).parse().ok()).unwrap_or(0);
                self.out.has_groups = true;
                self.group = group;
                self.faces_before_s.get_or_insert(self.out.faces.len());
                self.event(EventKind::Smooth(group), line_no);
            }
            Some(_) => {}
        }
        Ok(())
    }

    /// The common `v x y z` (three words [`decimal_f32`] reads, nothing after) read in one
    /// pass over `rest`, what [`Part::vertex`] would read of it; false (nothing read) for any
    /// other line, which then goes to [`Part::vertex`].
    #[inline]
    fn plain_position(&mut self, rest: &[u8]) -> bool {
        let mut xyz = [0.0f32; 3];
        let mut i = 0;
        for c in &mut xyz {
            while i < rest.len() && is_ws(rest[i]) {
                i += 1;
            }
            match decimal_prefix(&rest[i..]) {
                Some((x, n)) if rest.get(i + n).is_none_or(|&b| is_ws(b)) => {
                    *c = x;
                    i += n;
                }
                _ => return false,
            }
        }
        while i < rest.len() && is_ws(rest[i]) {
            i += 1;
        }
        if i != rest.len() {
            return false;
        }
        self.out.positions.extend_from_slice(&xyz);
        self.out.v_lines += 1;
        true
    }

    /// `v x y z`, `v x y z w` or `v x y z r g b`.
    fn vertex<'a>(&mut self, mut w: impl Iterator<Item = &'a [u8]>) -> Result<(), LineError> {
        let out = &mut self.out;
        read_floats(&mut w, &mut out.positions, 3, LineError::Position)?;
        out.v_lines += 1;
        let Some(first) = w.next() else {
            return Ok(());
        };
        match (w.next(), w.next()) {
            (None, _) => {
                let w = parse_f32(first).ok_or(LineError::Position)?;
                if w == 0.0 {
                    return Err(LineError::ScalingByZero);
                }
                for c in out.positions.iter_mut().rev().take(3) {
                    *c /= w;
                }
            }
            (Some(_), None) => return Err(LineError::Color),
            (Some(second), Some(third)) => {
                if w.next().is_some() {
                    return Err(LineError::Color);
                }
                out.v_colored += 1;
                for c in [first, second, third] {
                    match parse_f32(c) {
                        Some(x) => out.colors.push(x),
                        None => break,
                    }
                }
            }
        }
        Ok(())
    }

    /// The common `f` of position indices only (`f 1 2 3`: plain digits, at most 18 each)
    /// read in one pass over `rest`, what [`Part::face`] would read of it; false (nothing
    /// read) for any other line, which then goes to [`Part::face`].
    #[inline]
    fn plain_face(&mut self, rest: &[u8]) -> bool {
        let before = self.out.corners.len();
        let mut arity = 0u32;
        let mut i = 0;
        loop {
            while i < rest.len() && is_ws(rest[i]) {
                i += 1;
            }
            if i == rest.len() {
                break;
            }
            let start = i;
            let mut x = 0i64;
            while let Some(&b) = rest.get(i) {
                let d = b.wrapping_sub(b'0');
                if d > 9 {
                    break;
                }
                x = x * 10 + i64::from(d);
                i += 1;
                if i - start > 18 {
                    break;
                }
            }
            if i == start || i - start > 18 || rest.get(i).is_some_and(|&b| !is_ws(b)) {
                self.out.corners.truncate(before);
                return false;
            }
            self.out.corners.push([encode(x - 1), MISSING, MISSING]);
            arity += 1;
        }
        let group = if self.faces_before_s.is_some() {
            self.group
        } else {
            0
        };
        self.out.faces.push(Face {
            arity,
            group,
            uv: arity == 0,
            normal: arity == 0,
            line: false,
        });
        true
    }

    /// `f` or `l` (`line`) with the rest of its line in `w`: corners `v`, `v/vt`, `v//vn`,
    /// `v/vt/vn`, read byte by byte (the hot loop of a scan).
    fn face(&mut self, w: Words<'_>, line: bool) -> Result<(), LineError> {
        let counts = self.counts();
        let mut face = Face {
            arity: 0,
            group: 0,
            uv: true,
            normal: true,
            line,
        };
        if self.faces_before_s.is_some() {
            face.group = self.group;
        }
        let s = w.rest;
        let mut i = 0;
        loop {
            while i < s.len() && is_ws(s[i]) {
                i += 1;
            }
            if i == s.len() {
                break;
            }
            let mut idx = [MISSING; 3];
            let mut named = [false; 3];
            let mut slot = 0;
            loop {
                let start = i;
                // Plain digits are read as they are scanned; anything else (a sign, other
                // bytes, many digits) goes to `parse_index`.
                let mut plain = 0i64;
                while i < s.len() && s[i].is_ascii_digit() {
                    plain = plain.wrapping_mul(10).wrapping_add(i64::from(s[i] - b'0'));
                    i += 1;
                }
                let digits_end = i;
                while i < s.len() && s[i] != b'/' && !is_ws(s[i]) {
                    i += 1;
                }
                if i > start {
                    if slot >= 3 {
                        return Err(LineError::Face);
                    }
                    named[slot] = true;
                    let x = if i == digits_end && i - start <= 18 {
                        plain
                    } else {
                        parse_index(&s[start..i]).ok_or(LineError::Face)?
                    };
                    if x < 0 {
                        let at = self.out.corners.len();
                        self.relative
                            .push((at, slot as u8, counts[slot] as i64 + x));
                    } else {
                        idx[slot] = encode(x - 1);
                    }
                }
                if i < s.len() && s[i] == b'/' {
                    slot += 1;
                    i += 1;
                } else {
                    break;
                }
            }
            face.uv &= named[1];
            face.normal &= named[2];
            self.out.corners.push(idx);
            face.arity += 1;
        }
        self.out.faces.push(face);
        Ok(())
    }
}

/// tobj's `parse_floatn`: the next `n` words must be numbers (further words are ignored).
fn read_floats<'a>(
    w: &mut impl Iterator<Item = &'a [u8]>,
    out: &mut Vec<f32>,
    n: usize,
    err: LineError,
) -> Result<(), LineError> {
    for _ in 0..n {
        let x = w.next().and_then(parse_f32).ok_or(err)?;
        out.push(x);
    }
    Ok(())
}

/// Concatenates the ranges in file order: offsets for counts, lines and faces; relative indices
/// resolved; the group in force carried into each range. Stops after the first range with an
/// error (nothing after it was read).
fn merge(mut parts: Vec<Part>, bytes: &[u8]) -> Parsed {
    let stop = parts
        .iter()
        .position(|r| r.out.error.is_some())
        .map_or(parts.len(), |i| i + 1);
    parts.truncate(stop);
    // Each range's counts, first corner and first face in the whole file, and its faces.
    let mut offsets = Vec::with_capacity(parts.len());
    let (mut counts, mut corner0, mut face0) = ([0usize; 4], 0, 0);
    for r in &parts {
        offsets.push((counts, corner0, face0, r.out.faces.len()));
        for (c, n) in counts.iter_mut().zip(r.out.counts()) {
            *c += n;
        }
        corner0 += r.out.corners.len();
        face0 += r.out.faces.len();
    }
    let mut all = Parsed {
        positions: concat(&mut parts, |p| &mut p.positions),
        colors: concat(&mut parts, |p| &mut p.colors),
        texcoords: concat(&mut parts, |p| &mut p.texcoords),
        normals: concat(&mut parts, |p| &mut p.normals),
        corners: concat(&mut parts, |p| &mut p.corners),
        faces: concat(&mut parts, |p| &mut p.faces),
        ..Parsed::default()
    };
    let (mut lines, mut group) = (0usize, 0u32);
    for (r, (counts, corner0, face0, faces)) in parts.into_iter().zip(offsets) {
        let Part {
            out,
            relative,
            faces_before_s,
            lines: range_lines,
            ..
        } = r;
        for (c, slot, local) in relative {
            all.corners[corner0 + c][slot as usize] = encode(counts[slot as usize] as i64 + local);
        }
        let carried = faces_before_s.unwrap_or(faces);
        for f in &mut all.faces[face0..face0 + carried] {
            f.group = group;
        }
        for mut e in out.events {
            e.face += face0;
            e.line += lines;
            for (c, offset) in e.counts.iter_mut().zip(counts) {
                *c += offset;
            }
            if let EventKind::Smooth(g) = e.kind {
                group = g;
            }
            all.events.push(e);
        }
        all.v_lines += out.v_lines;
        all.v_colored += out.v_colored;
        all.has_groups |= out.has_groups;
        if let Some((line, e)) = out.error {
            all.error = Some((line + lines, e));
        }
        lines += range_lines;
    }
    // tobj's line count at the end: the newlines read, plus an unterminated last line.
    let newlines = memchr::memchr_iter(b'\n', bytes).count();
    all.last_line = newlines + usize::from(!bytes.ends_with(b"\n") || newlines == 0);
    all
}

/// One array of every range's [`Parsed`], concatenated in range order; the ranges' arrays are
/// freed. The first range's array is kept and grown in place (a file of one range is not
/// copied at all); the later ranges are copied each on its own task.
fn concat<T: Copy + Default + Send + Sync>(
    parts: &mut [Part],
    field: impl Fn(&mut Parsed) -> &mut Vec<T>,
) -> Vec<T> {
    let mut pieces = parts.iter_mut().map(|p| std::mem::take(field(&mut p.out)));
    let mut all = pieces.next().unwrap_or_default();
    let pieces: Vec<Vec<T>> = pieces.collect();
    let first = all.len();
    let rest: usize = pieces.iter().map(Vec::len).sum();
    if rest == 0 {
        return all;
    }
    all.reserve_exact(rest);
    all.resize(first + rest, T::default());
    let mut jobs = Vec::with_capacity(pieces.len());
    let mut tail = &mut all[first..];
    for piece in &pieces {
        let (run, after) = tail.split_at_mut(piece.len());
        jobs.push((run, &piece[..]));
        tail = after;
    }
    jobs.into_par_iter()
        .for_each(|(run, piece)| run.copy_from_slice(piece));
    all
}

/// A line's text for messages (lossy), without its line break.
pub(super) fn text_of_line(bytes: &[u8], line: usize) -> Cow<'_, str> {
    let raw = bytes.split(|&b| b == b'\n').nth(line.saturating_sub(1));
    String::from_utf8_lossy(raw.unwrap_or_default())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `parse_f32` must give `str::parse`'s bits (or its refusal) for every word.
    fn same_as_std(w: &str) {
        let ours = parse_f32(w.as_bytes()).map(f32::to_bits);
        let std = w.parse::<f32>().ok().map(f32::to_bits);
        assert_eq!(ours, std, "{w:?}");
    }

    #[test]
    fn numbers_read_as_str_parse_reads_them() {
        for w in [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.000",
            "1",
            "-1",
            "+1.5",
            "1.",
            ".5",
            "-.5",
            "1e5",
            "1E5",
            "1e+5",
            "1e-5",
            "1.5e-07",
            "1e",
            "1e+",
            "e5",
            "-",
            "+",
            ".",
            "1..2",
            "1.2.3",
            "1,5",
            "0x10",
            "inf",
            "-inf",
            "NaN",
            "infinity",
            "1e39",
            "-1e39",
            "1e-46",
            "1e-40",
            "3.4028235e38",
            "3.4028236e38",
            "1.17549435e-38",
            "00000000000000000000001.5",
            "0.000000000000000000000000000123",
            "12345678901234567890",
            "1234567890123456789",
            "9007199254740993",
            "0.1",
            "0.2",
            "0.3",
            "16777217",
            "16777216.5",
            "33554435",
            "1.00000005960464477539062500001",
            "1.000000059604644775390625",
            "0.011507454",
            "0.00013157532",
            "-0.00202200",
            "1e0000",
            "1e00022",
            "2e-22",
        ] {
            same_as_std(w);
        }
    }

    /// Marsaglia's xorshift64 from `s` (non-zero): the tests' deterministic random words.
    fn xorshift(mut s: u64) -> impl FnMut() -> u64 {
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    /// A `v` line read by the one-pass path (or refused by it and read by `vertex`) gives what
    /// `vertex` alone gives: the same floats, counts and error.
    fn same_as_vertex(line: &str) {
        let mut fast = Part::default();
        let fast_result = fast.statement(line.as_bytes(), None, 1);
        let mut slow = Part::default();
        let mut w = words(line.as_bytes());
        assert_eq!(w.next(), Some(&b"v"[..]), "{line:?}");
        let slow_result = slow.vertex(w);
        assert_eq!(fast_result, slow_result, "{line:?}");
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&fast.out.positions),
            bits(&slow.out.positions),
            "{line:?}"
        );
        assert_eq!(bits(&fast.out.colors), bits(&slow.out.colors), "{line:?}");
        assert_eq!(fast.out.v_lines, slow.out.v_lines, "{line:?}");
        assert_eq!(fast.out.v_colored, slow.out.v_colored, "{line:?}");
    }

    #[test]
    fn plain_positions_read_as_vertex_reads_them() {
        for line in [
            "v 1 2 3",
            "v  -0.5257311\t0.8506508   0  ",
            "v 1 2 3\r",
            "v 1 2",
            "v 1 2 3 4",
            "v 1 2 3 0",
            "v 1 2 3 0.5 0.5 0.5",
            "v 1 2 3 0.5 0.5",
            "v 1. 2 3",
            "v .5 2 3",
            "v 1e5 -2E-3 +3e+07",
            "v 1e12345 2 3",
            "v 1,5 2 3",
            "v 1 2 3#",
            "v 1 2 3 # comment",
            "v inf 2 3",
            "v 1 2 NaN",
            "v 12345678901234567890 0 0",
            "v 0.000000000000000000000000000123 1 1",
            "v 3.4028236e38 0 0",
            "v 1e-46 0 0",
            "v 1x 2 3",
            "v - 2 3",
            "v",
            "v ",
        ] {
            same_as_vertex(line);
        }
        let mut next = xorshift(0x2545_f491_4f6c_dd1du64);
        for _ in 0..50_000 {
            let r = [next(), next(), next()];
            let [x, y, z] = r.map(|r| f32::from_bits(r as u32));
            let d = (r[0] >> 40) as usize % 12;
            same_as_vertex(&format!("v {x} {y} {z}"));
            same_as_vertex(&format!("v {x:e} {y:.d$} {z:.d$}"));
            same_as_vertex(&format!("v {x:.d$} {y:.d$} {z:.d$} {}", (r[1] >> 50) % 3));
        }
    }

    /// An `f` line read by the one-pass path (or refused by it and read by `face`) gives what
    /// `face` alone gives: the same corners, faces, relative indices and error.
    fn same_as_face(line: &str, group: Option<u32>) {
        let setup = |p: &mut Part| {
            p.out.positions = vec![0.0; 30];
            if let Some(g) = group {
                p.faces_before_s = Some(0);
                p.group = g;
            }
        };
        let (mut fast, mut slow) = (Part::default(), Part::default());
        setup(&mut fast);
        setup(&mut slow);
        let fast_result = fast.statement(line.as_bytes(), None, 1);
        let mut w = words(line.as_bytes());
        assert_eq!(w.next(), Some(&b"f"[..]), "{line:?}");
        let slow_result = slow.face(w, false);
        assert_eq!(fast_result, slow_result, "{line:?}");
        assert_eq!(fast.out.corners, slow.out.corners, "{line:?}");
        assert_eq!(fast.out.faces, slow.out.faces, "{line:?}");
        assert_eq!(fast.relative, slow.relative, "{line:?}");
    }

    #[test]
    fn plain_faces_read_as_face_reads_them() {
        for line in [
            "f 1 2 3",
            "f 1 2 3 4 5",
            "f\t1  2\t3 \r",
            "f",
            "f ",
            "f 1",
            "f 0 2 3",
            "f 1 2 3#",
            "f 1 2 # 3",
            "f -1 -2 -3",
            "f +1 2 3",
            "f 1/1 2/2 3/3",
            "f 1//1 2//2 3//3",
            "f 1/2/3 4/5/6 7/8/9",
            "f 1 2 3/",
            "f 1 2 x",
            "f 1 2 3x",
            "f 4294967294 4294967295 4294967296",
            "f 999999999999999999 1 2",
            "f 1000000000000000000 1 2",
            "f 0000000000000000001 1 2",
            "f 12345678901234567890123 1 2",
        ] {
            same_as_face(line, None);
            same_as_face(line, Some(7));
        }
    }

    #[test]
    fn random_f32_words_read_as_str_parse_reads_them() {
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15u64);
        for _ in 0..200_000 {
            let r = next();
            let x = f32::from_bits(r as u32);
            if !x.is_finite() {
                continue;
            }
            same_as_std(&format!("{x}"));
            same_as_std(&format!("{x:e}"));
            let digits = (r >> 40) as usize % 12;
            same_as_std(&format!("{x:.digits$}"));
            // Decimals near halfway between two f32: the f32 midpoint, printed in full.
            let mid = (f64::from(x) + f64::from(f32::from_bits(r as u32 + 1))) / 2.0;
            same_as_std(&format!("{mid:.20e}"));
            same_as_std(&format!("{}", (r >> 11) % 100_000_000_000));
        }
    }
}
