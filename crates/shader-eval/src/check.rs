//! Up-front support check: finds, per function, the first construct the evaluator does not
//! implement (in the function itself or anything it calls), so that a call fails with a clear
//! message whatever the arguments, instead of only when an unsupported branch happens to run.

use super::math::math_arity;
use super::value::{array_len, inner_name, MAX_ARRAY_LEN};
use crate::{Error, Result};
use naga::{AddressSpace, Expression, Function, Literal, Module, ScalarKind, Statement, TypeInner};

/// For each function (by handle index): `Ok` if the evaluator supports everything it and its
/// callees use, else an error naming the construct and the function.
pub(super) fn check_functions(module: &Module, info: &naga::valid::ModuleInfo) -> Vec<Result<()>> {
    let mut out: Vec<Result<()>> = Vec::with_capacity(module.functions.len());
    for (handle, function) in module.functions.iter() {
        let name = function.name.as_deref().unwrap_or("<unnamed>");
        let own = check_function(module, &info[handle], function).map_err(|what| {
            Error::new(format!(
                "function '{name}' uses {what}, which the reference evaluator does not support"
            ))
        });
        // Callees have smaller handles (naga validates that), so their results exist.
        let result = own.and_then(|()| {
            let mut callees = Vec::new();
            collect_calls(&function.body, &mut callees);
            for callee in callees {
                if let Some(Err(e)) = out.get(callee.index()) {
                    return Err(e.clone().context(format!(
                        "function '{name}' calls '{}'",
                        module.functions[callee]
                            .name
                            .as_deref()
                            .unwrap_or("<unnamed>")
                    )));
                }
            }
            Ok(())
        });
        out.push(result);
    }
    out
}

fn collect_calls(block: &naga::Block, out: &mut Vec<naga::Handle<Function>>) {
    for stmt in block.iter() {
        match stmt {
            Statement::Call { function, .. } => out.push(*function),
            Statement::Block(b) => collect_calls(b, out),
            Statement::If { accept, reject, .. } => {
                collect_calls(accept, out);
                collect_calls(reject, out);
            }
            Statement::Switch { cases, .. } => {
                for c in cases {
                    collect_calls(&c.body, out);
                }
            }
            Statement::Loop {
                body, continuing, ..
            } => {
                collect_calls(body, out);
                collect_calls(continuing, out);
            }
            _ => {}
        }
    }
}

/// The first unsupported construct in `function` itself, described for a message.
fn check_function(
    module: &Module,
    info: &naga::valid::FunctionInfo,
    function: &Function,
) -> std::result::Result<(), String> {
    for arg in &function.arguments {
        check_type(module, &module.types[arg.ty].inner).map_err(|t| {
            format!(
                "a parameter '{}' of {t}",
                arg.name.as_deref().unwrap_or("?")
            )
        })?;
    }
    if let Some(result) = &function.result {
        check_type(module, &module.types[result.ty].inner)
            .map_err(|t| format!("a result of {t}"))?;
    }
    for (_, var) in function.local_variables.iter() {
        check_type(module, &module.types[var.ty].inner).map_err(|t| {
            format!(
                "a local variable '{}' of {t}",
                var.name.as_deref().unwrap_or("?")
            )
        })?;
    }
    // An expression that is never emitted (a constant, argument, ...) is only evaluated where
    // it is used; naga's glsl-in adds every module constant and global to every function, so
    // unused ones must not count. (Emitted expressions run whether used or not: they count.)
    let counts = |h: naga::Handle<Expression>, expr: &Expression| {
        info[h].ref_count > 0 || !expression_is_pre_emitted(expr)
    };
    // Statements and specific expressions first, so a texture sample or an atomic is reported
    // as such rather than as the global variable it reads.
    check_block(&function.body)?;
    for (h, expr) in function.expressions.iter() {
        if counts(h, expr) {
            check_expression(expr)?;
        }
    }
    // A private global is per-invocation state like a local. Any other global may be named and
    // indexed (an address: naga's glsl-in does so for every member of an anonymous uniform
    // block), but not read, written or queried.
    for (_, expr) in function.expressions.iter() {
        if let Expression::GlobalVariable(g) = expr {
            let var = &module.global_variables[*g];
            if var.space == AddressSpace::Private {
                check_type(module, &module.types[var.ty].inner)
                    .map_err(|t| format!("{} of {t}", global_description(module, *g)))?;
            } else if !info[*g].is_empty() {
                return Err(global_description(module, *g));
            }
        }
    }
    for (h, expr) in function.expressions.iter().filter(|&(h, e)| counts(h, e)) {
        let ty = info[h].ty.inner_with(&module.types);
        let global_address = match ty {
            TypeInner::Pointer { space, .. } | TypeInner::ValuePointer { space, .. } => {
                !evaluated_space(*space)
            }
            _ => matches!(expr, Expression::GlobalVariable(_)),
        };
        if global_address {
            continue;
        }
        check_type(module, ty).map_err(|t| {
            format!(
                "{t} (in expression [{}], {})",
                h.index(),
                expression_name(expr)
            )
        })?;
    }
    Ok(())
}

/// Expressions naga evaluates before execution or on function entry, never in an `Emit`.
fn expression_is_pre_emitted(expr: &Expression) -> bool {
    matches!(
        expr,
        Expression::Literal(_)
            | Expression::Constant(_)
            | Expression::Override(_)
            | Expression::ZeroValue(_)
            | Expression::FunctionArgument(_)
            | Expression::GlobalVariable(_)
            | Expression::LocalVariable(_)
    )
}

fn check_block(block: &naga::Block) -> std::result::Result<(), String> {
    for stmt in block.iter() {
        match stmt {
            Statement::Emit(_)
            | Statement::Break
            | Statement::Continue
            | Statement::Return { .. }
            | Statement::Store { .. }
            | Statement::Call { .. } => {}
            Statement::Block(b) => check_block(b)?,
            Statement::If { accept, reject, .. } => {
                check_block(accept)?;
                check_block(reject)?;
            }
            Statement::Switch { cases, .. } => {
                for c in cases {
                    check_block(&c.body)?;
                }
            }
            Statement::Loop {
                body, continuing, ..
            } => {
                check_block(body)?;
                check_block(continuing)?;
            }
            other => return Err(statement_name(other)),
        }
    }
    Ok(())
}

fn check_expression(expr: &Expression) -> std::result::Result<(), String> {
    match expr {
        Expression::Literal(lit) => match lit {
            Literal::F32(_)
            | Literal::I32(_)
            | Literal::U32(_)
            | Literal::Bool(_)
            | Literal::AbstractFloat(_)
            | Literal::AbstractInt(_) => Ok(()),
            other => Err(format!(
                "the literal {other:?} (only 32-bit types and bool are supported)"
            )),
        },
        Expression::Math { fun, .. } => match math_arity(*fun) {
            Some(_) => Ok(()),
            None => Err(format!("the built-in {fun:?}")),
        },
        // Globals are checked by use (see `check_function`).
        Expression::GlobalVariable(_)
        | Expression::Constant(_)
        | Expression::ZeroValue(_)
        | Expression::Compose { .. }
        | Expression::Access { .. }
        | Expression::AccessIndex { .. }
        | Expression::Splat { .. }
        | Expression::Swizzle { .. }
        | Expression::FunctionArgument(_)
        | Expression::LocalVariable(_)
        | Expression::Load { .. }
        | Expression::Unary { .. }
        | Expression::Binary { .. }
        | Expression::Select { .. }
        | Expression::Relational { .. }
        | Expression::As { .. }
        | Expression::Bitcast { .. }
        | Expression::CallResult(_) => Ok(()),
        other => Err(expression_name(other).to_string()),
    }
}

/// `Err(description)` unless values of this type are supported: 32-bit scalars and bool,
/// vectors of them, f32 matrices, fixed-size arrays and structs of supported types, and
/// pointers to such in the function and private spaces.
fn check_type(module: &Module, inner: &TypeInner) -> std::result::Result<(), String> {
    let scalar_ok = |s: naga::Scalar| {
        matches!(
            (s.kind, s.width),
            (ScalarKind::Float, 4)
                | (ScalarKind::Sint, 4)
                | (ScalarKind::Uint, 4)
                | (ScalarKind::Bool, _)
                | (ScalarKind::AbstractFloat, _)
                | (ScalarKind::AbstractInt, _)
        )
    };
    match inner {
        TypeInner::Scalar(s) | TypeInner::Vector { scalar: s, .. } if scalar_ok(*s) => Ok(()),
        TypeInner::Matrix { scalar, .. }
            if scalar.kind == ScalarKind::Float && scalar.width == 4 =>
        {
            Ok(())
        }
        TypeInner::Array { base, size, .. }
            if array_len(*size).is_some_and(|n| n <= MAX_ARRAY_LEN) =>
        {
            check_type(module, &module.types[*base].inner)
        }
        TypeInner::Struct { members, .. } => {
            for m in members {
                check_type(module, &module.types[m.ty].inner)?;
            }
            Ok(())
        }
        TypeInner::Pointer { base, space } if evaluated_space(*space) => {
            check_type(module, &module.types[*base].inner)
        }
        TypeInner::ValuePointer { scalar, space, .. }
            if evaluated_space(*space) && scalar_ok(*scalar) =>
        {
            Ok(())
        }
        other => Err(format!("type {}", inner_name(module, other))),
    }
}

/// Address spaces whose variables the evaluator holds: function locals and private globals.
fn evaluated_space(space: AddressSpace) -> bool {
    matches!(space, AddressSpace::Function | AddressSpace::Private)
}

/// "the global variable 'name' (address space uniform)" for messages.
pub(super) fn global_description(module: &Module, g: naga::Handle<naga::GlobalVariable>) -> String {
    let var = &module.global_variables[g];
    format!(
        "the global variable '{}' (address space {})",
        var.name.as_deref().unwrap_or("<unnamed>"),
        address_space_name(var.space)
    )
}

fn address_space_name(space: AddressSpace) -> String {
    match space {
        AddressSpace::Function => "function".to_string(),
        AddressSpace::Private => "private".to_string(),
        AddressSpace::WorkGroup => "workgroup".to_string(),
        AddressSpace::Uniform => "uniform".to_string(),
        AddressSpace::Storage { .. } => "storage".to_string(),
        AddressSpace::Handle => "handle (texture/sampler)".to_string(),
        other => format!("{other:?}"),
    }
}

/// A readable name for an expression kind, e.g. "texture sampling (ImageSample)".
pub(super) fn expression_name(expr: &Expression) -> String {
    match expr {
        Expression::ImageSample { .. } => "texture sampling (ImageSample)".to_string(),
        Expression::ImageLoad { .. } => "texture load (ImageLoad)".to_string(),
        Expression::ImageQuery { .. } => "texture query (ImageQuery)".to_string(),
        Expression::Derivative { .. } => "a derivative (dpdx/dFdx, Derivative)".to_string(),
        Expression::AtomicResult { .. } => "an atomic operation (AtomicResult)".to_string(),
        Expression::Override(_) => "a pipeline override constant (Override)".to_string(),
        Expression::ArrayLength(_) => "a runtime array length (ArrayLength)".to_string(),
        Expression::GlobalVariable(_) => "a global variable (GlobalVariable)".to_string(),
        Expression::WorkGroupUniformLoadResult { .. } => {
            "a workgroup uniform load (WorkGroupUniformLoadResult)".to_string()
        }
        Expression::SubgroupBallotResult | Expression::SubgroupOperationResult { .. } => {
            "a subgroup operation".to_string()
        }
        Expression::Math { fun, .. } => format!("Math {fun:?}"),
        Expression::Binary { op, .. } => format!("Binary {op:?}"),
        Expression::Unary { op, .. } => format!("Unary {op:?}"),
        Expression::Relational { fun, .. } => format!("Relational {fun:?}"),
        other => {
            // The variant name only: `Compose { .. }` -> "Compose".
            let debug = format!("{other:?}");
            debug
                .split(|c: char| !c.is_alphanumeric())
                .next()
                .unwrap_or("expression")
                .to_string()
        }
    }
}

/// A readable name for a statement kind, e.g. "discard (Kill)".
pub(super) fn statement_name(stmt: &Statement) -> String {
    match stmt {
        Statement::Kill => "discard (Kill)".to_string(),
        Statement::ControlBarrier(_) | Statement::MemoryBarrier(_) => "a barrier".to_string(),
        Statement::ImageStore { .. } => "a texture store (ImageStore)".to_string(),
        Statement::Atomic { .. } => "an atomic operation (Atomic)".to_string(),
        Statement::ImageAtomic { .. } => "an image atomic (ImageAtomic)".to_string(),
        Statement::WorkGroupUniformLoad { .. } => "a workgroup uniform load".to_string(),
        other => {
            let debug = format!("{other:?}");
            debug
                .split(|c: char| !c.is_alphanumeric())
                .next()
                .unwrap_or("statement")
                .to_string()
        }
    }
}
