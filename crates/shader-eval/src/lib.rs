//! shader-eval: a reference shader evaluator. Runs WGSL/GLSL functions on the CPU, in f32,
//! by interpreting naga's IR, so tests prove the snippets' actual source (not a copy) is safe.
//!
//! # API
//! ```text
//! Program::from_source(Language::Wgsl | Language::Glsl, src) -> Result<Program>   (parse + validate)
//! Program::from_wgsl(src) / Program::from_glsl(src)
//! program.function_names() -> Vec<String>
//! program.call("curv_diffuse_gain", &[Value::F32(c), ...]) -> Result<Value>
//! program.make_struct("CurvParams", &[("alpha", Value::F32(0.5)), ...]) -> Result<Value>
//! program.field(&value, "CurvParams", "alpha") -> Result<&Value>
//! ```
//! WGSL is parsed as is. A GLSL snippet has no `#version` line (the includer supplies it) and no
//! entry point: its `#version` line, if any, is replaced by `#version 450`, or one is prepended,
//! and `void main() {}` is appended, as naga's glsl-in needs; it is parsed as a fragment stage.
//!
//! # Supported subset
//! Scalars and vectors of f32/i32/u32/bool, f32 matrices (column-major), fixed-size arrays and
//! structs of those; literals, constants and global constant expressions, zero values, compose,
//! splat, swizzle, access/access-index (vector components, matrix columns, array elements, struct
//! fields, through pointers to local variables too), unary/binary operators (matrix products and
//! sums included), comparisons, logical operators, select, relational all/any/isNan/isInf, casts
//! (`As`), bitcasts between 32-bit types, local variables and private globals (load/store; each
//! call is a fresh invocation starting from the initialisers), if/else, switch, loops (break,
//! continue, break-if; at most [`LOOP_ITERATION_CAP`] iterations per call), return, calls to user
//! functions (nesting at most [`CALL_DEPTH_CAP`] deep; naga's validator already rejects recursion),
//! GLSL `out`/`inout` parameters (pointers to the caller's locals), and the math built-ins listed
//! in `math.rs` (with `transpose` and `determinant`). Before any call, the function and everything
//! it calls are checked for constructs outside this subset (textures, reads and writes of uniform,
//! storage and other non-private globals (a function that merely sits beside them is fine),
//! atomics, derivatives, overrides, runtime-sized arrays, discard, barriers, f16/f64, unlisted
//! built-ins such as `modf`, `countOneBits`, `inverse` or `outerProduct`); any one is an error
//! naming the construct and the function, whatever the arguments. The interpreter never panics:
//! every failure is an `Err`.
//!
//! # GPU semantics (where Rust's differ; each op is computed and rounded in f32)
//! Edge cases marked "measured" are in `tests/eval_semantics.json` (of this crate), checked here
//! (tests/evaluator.rs) and on Mesa's lavapipe (WGSL via wgpu) and llvmpipe (GLSL 330 via
//! moderngl) by tests/python/test_eval_semantics_gpu.py. Where the specs leave a result
//! undefined, the evaluator keeps the non-finite value a plain implementation gives, so a snippet
//! that relies on it fails its finite-output tests.
//!
//! | construct | evaluator | why |
//! |---|---|---|
//! | `pow(x, y)` | `exp2(y * log2(x))`: NaN for x < 0; `pow(0, y<0)` = inf, `pow(0, 0)` = NaN | GLSL (4.60 §8.2) and WGSL leave x < 0 and x = 0 with y <= 0 undefined, giving pow the precision of `exp2(y * log2(x))`; measured: NaN for x < 0 on both drivers (Rust's `powf(-2, 2)` = 4), but 0 for x = 0, y <= 0 |
//! | `clamp(x, lo, hi)` | `min(max(x, lo), hi)`, also for lo > hi (gives hi) | SPIR-V `FClamp` and Mesa compute it so (measured); WGSL allows this or the median; GLSL leaves lo > hi undefined |
//! | `min`/`max` | IEEE 754-2019 minimumNumber/maximumNumber: a NaN operand yields the other one; -0 < +0 | measured on both drivers; the specs allow either; Rust's `f32::min` leaves the zero sign unspecified |
//! | `saturate(x)` | `clamp(x, 0, 1)`: NaN gives 0, -0 gives +0 | measured |
//! | `normalize(v)` | `v / length(v)`; the zero vector gives NaN (0/0) | WGSL/GLSL definition; measured |
//! | `length(v)` | `sqrt(dot(v, v))`, so huge v overflows to inf; scalar: `abs(x)` | WGSL definition; measured |
//! | `inverseSqrt(x)` | `1 / sqrt(x)`: inf at 0, NaN below 0 | undefined for x <= 0 in the specs; measured |
//! | `sign(x)` | 1 above 0, -1 below, +0 otherwise (also for -0 and NaN) | measured; Rust's `signum` gives 1 for 0 and NaN for NaN |
//! | `round(x)` | ties to even | WGSL; GLSL lets ties go either way, naga maps `round` and `roundEven` to one op; measured |
//! | `fract(x)` | `x - floor(x)` (1.0 for tiny negative x) | WGSL/GLSL definition; measured |
//! | `step(edge, x)` | `edge <= x ? 1 : 0` (NaN gives 0) | WGSL text; llvmpipe agrees, lavapipe gives 1 for NaN (naga emits SPIR-V `Step`, `x < edge ? 0 : 1`) |
//! | `smoothstep(lo, hi, x)` | `t = clamp((x - lo) / (hi - lo), 0, 1); t * t * (3 - 2 t)` | WGSL/GLSL definition, lo >= hi not special-cased; measured |
//! | `mix(x, y, a)` | `x * (1 - a) + y * a` | GLSL definition (WGSL's example); measured |
//! | `fma(a, b, c)` | `a * b + c`, two roundings | measured: lavapipe does not fuse; the specs allow either |
//! | `dot`, `length`, `cross`, `M * v`, `determinant`, ... | products and sums left to right, each rounded, no fusing (`M * v` = `col0 v0 + col1 v1 + ...`; determinant by cofactors along the first row) | the specs fix neither order nor fusing; this is the plain reading |
//! | f32 `%` | `x - y * trunc(x / y)` | WGSL definition; GLSL `mod` becomes `x - y * floor(x / y)` in naga's IR; measured |
//! | i32/u32 `/` by 0, `MIN / -1` | the dividend | WGSL (naga polyfills it; measured); GLSL leaves it undefined (llvmpipe: 0) |
//! | i32/u32 `%` by 0, `MIN % -1` | 0 | WGSL; GLSL undefined (llvmpipe: -1) |
//! | integer `+ - *`, negate, `abs(MIN)` | wrap around | WGSL two's complement |
//! | shifts | shift amount taken mod 32 | WGSL runtime rule |
//! | f32 -> i32/u32 | round toward zero; out of range gives the nearest value; NaN gives 0 | WGSL; naga clamps to [-2^31, 2147483520] first (lavapipe: 2147483520 for 1e10); GLSL undefined |
//! | exp/log/trig | Rust's f32 functions (`exp` overflow = inf, `log(0)` = -inf, `log(x<0)` = NaN) | the specs only bound the error; edges measured |
//! | denormals | kept | lavapipe keeps them, llvmpipe's GL flushes them to zero (measured) |
//! | dynamic index out of range | error | WGSL clamps or returns an indeterminate value; never guessed |
//! | variables read before written | 0 (zero value of the type) | WGSL zero-initialises; GLSL leaves them undefined |
//!
//! Constant expressions (`const` declarations, literal-only operations) are folded by naga while
//! parsing, as a driver's compiler would fold them (WGSL abstract numerics in f64); the
//! evaluator sees their results.

mod check;
mod error;
mod exec;
mod math;
mod value;

pub use error::{Error, Result};
pub use value::Value;

/// Source language of a [`Program`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Language {
    Wgsl,
    Glsl,
}

impl Language {
    /// "WGSL" or "GLSL" (for messages).
    pub fn name(self) -> &'static str {
        match self {
            Language::Wgsl => "WGSL",
            Language::Glsl => "GLSL",
        }
    }
}

use error::bail;
use naga::{Handle, Module, ShaderStage, TypeInner};
use std::collections::HashMap;

/// Maximum nesting of user function calls in one [`Program::call`].
pub const CALL_DEPTH_CAP: usize = 64;
/// Maximum total loop iterations in one [`Program::call`]; more is reported as a runaway loop.
pub const LOOP_ITERATION_CAP: u64 = 1_000_000;

/// A parsed and validated shader module, ready to have its functions called.
#[derive(Debug)]
pub struct Program {
    module: Module,
    /// Function name -> handles (GLSL allows overloads).
    functions: HashMap<String, Vec<Handle<naga::Function>>>,
    /// Value of every global (constant) expression, or why it has none.
    global_values: Vec<Result<Value>>,
    /// Per function: `Err` naming the first unsupported construct in it or in a callee.
    support: Vec<Result<()>>,
}

impl Program {
    /// Parses and validates `src`. GLSL: replaces or prepends the version line with
    /// `#version 450` and appends `void main() {}` (see the module docs). Errors carry naga's
    /// diagnostic with the source line.
    pub fn from_source(lang: Language, src: &str) -> Result<Program> {
        let (module, text) = match lang {
            Language::Wgsl => {
                let module = naga::front::wgsl::parse_str(src).map_err(|e| {
                    Error::new(format!("WGSL parse error: {}", e.emit_to_string(src)))
                })?;
                (module, src.to_string())
            }
            Language::Glsl => {
                let text = glsl_for_naga(src);
                let options = naga::front::glsl::Options::from(ShaderStage::Fragment);
                let module = naga::front::glsl::Frontend::default()
                    .parse(&options, &text)
                    .map_err(|e| {
                        Error::new(format!(
                            "GLSL parse error (source as given to naga, with #version 450 and an \
                             empty main): {}",
                            e.emit_to_string(&text)
                        ))
                    })?;
                (module, text)
            }
        };
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .map_err(|e| {
            Error::new(format!(
                "{} validation error: {}",
                lang.name(),
                e.emit_to_string(&text)
            ))
        })?;
        Ok(Program::new(lang, module, info))
    }

    /// [`Program::from_source`] for WGSL.
    pub fn from_wgsl(src: &str) -> Result<Program> {
        Program::from_source(Language::Wgsl, src)
    }

    /// [`Program::from_source`] for GLSL (no `#version` line and no `main` needed).
    pub fn from_glsl(src: &str) -> Result<Program> {
        Program::from_source(Language::Glsl, src)
    }

    fn new(lang: Language, module: Module, info: naga::valid::ModuleInfo) -> Program {
        let mut functions: HashMap<String, Vec<Handle<naga::Function>>> = HashMap::new();
        for (handle, function) in module.functions.iter() {
            match &function.name {
                // naga's glsl-in keeps the appended empty `main` as a function too.
                Some(name) if lang == Language::Glsl && name == "main" => {}
                Some(name) => functions.entry(name.clone()).or_default().push(handle),
                None => {}
            }
        }
        let global_values = exec::evaluate_global_expressions(&module);
        let support = check::check_functions(&module, &info);
        Program {
            module,
            functions,
            global_values,
            support,
        }
    }

    /// Names of the module's functions (not entry points), in declaration order, each once.
    pub fn function_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for (_, function) in self.module.functions.iter() {
            if let Some(name) = &function.name {
                if self.functions.contains_key(name) && !names.contains(name) {
                    names.push(name.clone());
                }
            }
        }
        names
    }

    /// Calls function `name` with `args` (checked against its parameter types: `Value::F32` for
    /// `f32`, `Value::Vector` of scalars for vectors, `Value::Matrix` of column vectors,
    /// `Value::Array` of elements, `Value::Struct` of members in declaration order) and
    /// evaluates it in f32 with GPU semantics (module docs). Errors: unknown function, wrong
    /// argument count or type, any unsupported construct in the function or its callees,
    /// runaway loops and over-deep calls. Cost: proportional to the operations executed.
    pub fn call(&self, name: &str, args: &[Value]) -> Result<Value> {
        let handle = self.resolve_function(name, args)?;
        if let Err(e) = &self.support[handle.index()] {
            return Err(e.clone());
        }
        match exec::call_function(self, handle, args)? {
            Some(v) => Ok(v),
            None => bail!("function '{name}' returns no value"),
        }
    }

    /// Picks the overload of `name` whose parameter types match `args`.
    fn resolve_function(&self, name: &str, args: &[Value]) -> Result<Handle<naga::Function>> {
        let Some(candidates) = self.functions.get(name) else {
            bail!(
                "no function named '{name}' in the shader (functions: {})",
                self.function_names().join(", ")
            );
        };
        let mut mismatch = None;
        for &handle in candidates {
            match self.check_arguments(handle, args) {
                Ok(()) => return Ok(handle),
                Err(e) => mismatch = mismatch.or(Some(e)),
            }
        }
        Err(mismatch.unwrap_or_else(|| Error::new(format!("function '{name}' not found"))))
    }

    fn check_arguments(&self, handle: Handle<naga::Function>, args: &[Value]) -> Result<()> {
        let function = &self.module.functions[handle];
        let name = function.name.as_deref().unwrap_or("?");
        if function.arguments.len() != args.len() {
            bail!(
                "function '{name}' takes {} argument(s) ({}), got {}",
                function.arguments.len(),
                function
                    .arguments
                    .iter()
                    .map(|a| format!(
                        "{}: {}",
                        a.name.as_deref().unwrap_or("?"),
                        value::type_name(&self.module, a.ty)
                    ))
                    .collect::<Vec<_>>()
                    .join(", "),
                args.len()
            );
        }
        for (i, (param, arg)) in function.arguments.iter().zip(args).enumerate() {
            if let TypeInner::Pointer { .. } = self.module.types[param.ty].inner {
                bail!(
                    "function '{name}': parameter {i} ('{}') is an out/inout or pointer parameter; \
                     only functions with value parameters can be called from outside",
                    param.name.as_deref().unwrap_or("?")
                );
            }
            if !value::matches_type(&self.module, param.ty, arg) {
                bail!(
                    "function '{name}': argument {i} ('{}') must be {}, got {}",
                    param.name.as_deref().unwrap_or("?"),
                    value::type_name(&self.module, param.ty),
                    arg.describe()
                );
            }
        }
        Ok(())
    }

    /// The handle of the struct type called `type_name`, and its members.
    fn struct_type(&self, type_name: &str) -> Result<(Handle<naga::Type>, &[naga::StructMember])> {
        for (handle, ty) in self.module.types.iter() {
            if ty.name.as_deref() == Some(type_name) {
                if let TypeInner::Struct { members, .. } = &ty.inner {
                    return Ok((handle, members));
                }
            }
        }
        bail!("no struct type named '{type_name}' in the shader")
    }

    /// Builds a `Value::Struct` of struct type `type_name` from `(field name, value)` pairs;
    /// every field must be given exactly once with a value of the field's type.
    pub fn make_struct(&self, type_name: &str, fields: &[(&str, Value)]) -> Result<Value> {
        let (_, members) = self.struct_type(type_name)?;
        for (field, _) in fields {
            if !members.iter().any(|m| m.name.as_deref() == Some(field)) {
                bail!("struct '{type_name}' has no field '{field}'");
            }
        }
        let mut values = Vec::with_capacity(members.len());
        for member in members {
            let member_name = member.name.as_deref().unwrap_or("?");
            let mut given = fields.iter().filter(|(f, _)| *f == member_name);
            let Some((_, v)) = given.next() else {
                bail!("struct '{type_name}': field '{member_name}' not given");
            };
            if given.next().is_some() {
                bail!("struct '{type_name}': field '{member_name}' given twice");
            }
            if !value::matches_type(&self.module, member.ty, v) {
                bail!(
                    "struct '{type_name}': field '{member_name}' must be {}, got {}",
                    value::type_name(&self.module, member.ty),
                    v.describe()
                );
            }
            values.push(v.clone());
        }
        Ok(Value::Struct(values))
    }

    /// The field `field` of `value`, a struct of type `type_name` (e.g. a function's result).
    pub fn field<'v>(&self, value: &'v Value, type_name: &str, field: &str) -> Result<&'v Value> {
        let (handle, members) = self.struct_type(type_name)?;
        if !value::matches_type(&self.module, handle, value) {
            bail!("value {} is not a struct '{type_name}'", value.describe());
        }
        let Some(index) = members
            .iter()
            .position(|m| m.name.as_deref() == Some(field))
        else {
            bail!("struct '{type_name}' has no field '{field}'");
        };
        match value {
            Value::Struct(fields) => Ok(&fields[index]),
            _ => bail!("value {} is not a struct", value.describe()),
        }
    }
}

/// The GLSL text handed to naga: version line swapped for (or preceded by) `#version 450`, and
/// an empty `main` appended unless the source defines one (a whole shader, not a snippet).
/// Replacing in place keeps naga's line numbers equal to the snippet's.
fn glsl_for_naga(src: &str) -> String {
    let mut out = String::with_capacity(src.len() + 40);
    let mut replaced = false;
    for line in src.lines() {
        if !replaced && line.trim_start().starts_with("#version") {
            out.push_str("#version 450");
            replaced = true;
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    if !replaced {
        out.insert_str(0, "#version 450\n");
    }
    if !defines_main(src) {
        out.push_str("void main() {}\n");
    }
    out
}

/// Whether GLSL source (outside comments) defines `void main(`.
fn defines_main(src: &str) -> bool {
    let code = strip_comments(src);
    code.match_indices("main").any(|(i, _)| {
        let before = code[..i].trim_end();
        let after = code[i + 4..].trim_start();
        let starts_word = before
            .strip_suffix("void")
            .is_some_and(|b| !b.ends_with(|c: char| c.is_alphanumeric() || c == '_'));
        starts_word && before.len() < i && after.starts_with('(')
    })
}

/// GLSL source with `//` and `/* */` comments replaced by spaces.
fn strip_comments(src: &str) -> String {
    let mut out = String::with_capacity(src.len());
    let mut rest = src;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("//") {
            let end = r.find('\n').unwrap_or(r.len());
            out.push(' ');
            rest = &r[end..];
        } else if let Some(r) = rest.strip_prefix("/*") {
            let end = r.find("*/").map_or(r.len(), |e| e + 2);
            out.push(' ');
            rest = &r[end..];
        } else {
            let c = rest.chars().next().unwrap_or(' ');
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}
