//! The tree-walking interpreter over a naga function: statements in order, expressions when
//! their `Emit` statement runs (so a `Load` after a `Store` sees the stored value), with a
//! per-call cache of emitted values.

use super::value::{zero_value, Value};
use super::{math, Program, CALL_DEPTH_CAP, LOOP_ITERATION_CAP};
use crate::{bail, Error, Result};
use naga::{Expression, Function, Handle, Literal, Module, Statement, SwitchValue, TypeInner};

/// What an expression evaluates to: a value, a pointer into a local or private variable, or
/// the address of (a part of) another global (uniform, storage, texture, ...), which may be
/// computed but never read or written.
#[derive(Debug, Clone)]
enum Slot {
    Value(Value),
    Pointer(Pointer),
    Global(Handle<naga::GlobalVariable>),
}

/// A pointer to (a component, column, element or member of) a variable.
#[derive(Debug, Clone)]
struct Pointer {
    root: Root,
    path: Vec<u32>,
}

/// The variable a [`Pointer`] points into.
#[derive(Debug, Clone, Copy)]
enum Root {
    /// Local variable `local` of the active call frame `frame`.
    Local { frame: usize, local: usize },
    /// A private-address-space global (per-invocation state), by global variable index.
    Private(usize),
}

/// How a statement left control flow.
enum Flow {
    Next,
    Break,
    Continue,
    Return(Option<Slot>),
}

/// One active call: its function, arguments and the values of its emitted expressions.
struct Frame<'p> {
    function: &'p Function,
    index: usize,
    depth: usize,
    args: Vec<Slot>,
    cache: Vec<Option<Slot>>,
}

struct Interp<'p> {
    program: &'p Program,
    /// Local variables of every active frame, outermost first.
    locals: Vec<Vec<Value>>,
    /// Private globals by index, set to their initial value when first touched: every
    /// invocation starts from the initialisers.
    privates: Vec<Option<Value>>,
    iterations: u64,
    /// Names of the active functions, outermost first (for error messages).
    names: Vec<&'p str>,
    /// Whether an error already carries its call chain.
    error_placed: bool,
}

/// Runs function `handle` with value arguments already checked against its parameters.
pub(super) fn call_function(
    program: &Program,
    handle: Handle<Function>,
    args: &[Value],
) -> Result<Option<Value>> {
    let mut interp = Interp {
        program,
        locals: Vec::new(),
        privates: vec![None; program.module.global_variables.len()],
        iterations: 0,
        names: Vec::new(),
        error_placed: false,
    };
    let args = args.iter().cloned().map(Slot::Value).collect();
    match interp.run(handle, args, 0)? {
        None => Ok(None),
        Some(Slot::Value(v)) => Ok(Some(v)),
        Some(Slot::Pointer(_) | Slot::Global(_)) => bail!("function returned a pointer"),
    }
}

/// Evaluates every global (constant) expression in arena order; operands precede their users.
pub(super) fn evaluate_global_expressions(module: &Module) -> Vec<Result<Value>> {
    let mut values: Vec<Result<Value>> = Vec::with_capacity(module.global_expressions.len());
    for (handle, expr) in module.global_expressions.iter() {
        let v = pure(
            module,
            &values,
            expr,
            &mut |h| match values.get(h.index()) {
                Some(Ok(v)) => Ok(v.clone()),
                Some(Err(e)) => Err(e.clone()),
                None => bail!(
                    "global expression [{}] used before it is defined",
                    h.index()
                ),
            },
        )
        .map_err(|e| e.context(format!("global expression [{}]", handle.index())));
        values.push(v);
    }
    values
}

fn function_name(f: &Function) -> &str {
    f.name.as_deref().unwrap_or("<unnamed>")
}

impl<'p> Interp<'p> {
    fn run(
        &mut self,
        handle: Handle<Function>,
        args: Vec<Slot>,
        depth: usize,
    ) -> Result<Option<Slot>> {
        let program = self.program;
        let function = &program.module.functions[handle];
        self.names.push(function_name(function));
        let result = if depth >= CALL_DEPTH_CAP {
            Err(Error::new(format!(
                "call depth exceeds {CALL_DEPTH_CAP} (runaway recursion?)"
            )))
        } else {
            let mut frame = Frame {
                function,
                index: self.locals.len(),
                depth,
                args,
                cache: vec![None; function.expressions.len()],
            };
            let result = self.enter(&mut frame);
            self.locals.truncate(frame.index);
            result
        };
        // The frame where an error arises names itself and its callers, once.
        let result = result.map_err(|e| {
            if self.error_placed {
                e
            } else {
                self.error_placed = true;
                e.context(call_chain(&self.names))
            }
        });
        self.names.pop();
        result
    }

    fn enter(&mut self, frame: &mut Frame<'p>) -> Result<Option<Slot>> {
        let module = &self.program.module;
        self.locals
            .push(Vec::with_capacity(frame.function.local_variables.len()));
        for (_, var) in frame.function.local_variables.iter() {
            let v = match var.init {
                Some(init) => self.value(frame, init)?,
                None => zero_value(module, var.ty).map_err(|what| {
                    Error::new(format!(
                        "local variable '{}' has unsupported {what}",
                        var.name.as_deref().unwrap_or("?")
                    ))
                })?,
            };
            self.locals[frame.index].push(v);
        }
        let body = &frame.function.body;
        match self.block(frame, body)? {
            Flow::Return(v) => Ok(v),
            Flow::Next => Ok(None),
            Flow::Break | Flow::Continue => bail!("break/continue outside a loop"),
        }
    }

    fn block(&mut self, frame: &mut Frame<'p>, block: &'p naga::Block) -> Result<Flow> {
        for stmt in block.iter() {
            match self.statement(frame, stmt)? {
                Flow::Next => {}
                other => return Ok(other),
            }
        }
        Ok(Flow::Next)
    }

    fn statement(&mut self, frame: &mut Frame<'p>, stmt: &'p Statement) -> Result<Flow> {
        match stmt {
            Statement::Emit(range) => {
                for h in range.clone() {
                    let slot = self
                        .eval(frame, h)
                        .map_err(|e| e.context(expression_context(frame.function, h)))?;
                    frame.cache[h.index()] = Some(slot);
                }
            }
            Statement::Block(b) => return self.block(frame, b),
            Statement::If {
                condition,
                accept,
                reject,
            } => {
                let c = self.bool_value(frame, *condition)?;
                return self.block(frame, if c { accept } else { reject });
            }
            Statement::Switch { selector, cases } => {
                let sel = self.value(frame, *selector)?;
                let matches = |v: &SwitchValue| match (v, &sel) {
                    (SwitchValue::I32(a), Value::I32(b)) => a == b,
                    (SwitchValue::U32(a), Value::U32(b)) => a == b,
                    _ => false,
                };
                let start = cases
                    .iter()
                    .position(|c| matches(&c.value))
                    .or_else(|| cases.iter().position(|c| c.value == SwitchValue::Default));
                if let Some(start) = start {
                    for case in &cases[start..] {
                        match self.block(frame, &case.body)? {
                            Flow::Next if case.fall_through => {}
                            // A break (or the end of a case) leaves the switch.
                            Flow::Next | Flow::Break => break,
                            other => return Ok(other),
                        }
                    }
                }
            }
            Statement::Loop {
                body,
                continuing,
                break_if,
            } => loop {
                self.iterations += 1;
                if self.iterations > LOOP_ITERATION_CAP {
                    bail!("loop ran more than {LOOP_ITERATION_CAP} iterations (runaway loop?)");
                }
                match self.block(frame, body)? {
                    Flow::Break => break,
                    Flow::Return(v) => return Ok(Flow::Return(v)),
                    Flow::Next | Flow::Continue => {}
                }
                match self.block(frame, continuing)? {
                    Flow::Next => {}
                    Flow::Break => break,
                    Flow::Return(v) => return Ok(Flow::Return(v)),
                    Flow::Continue => bail!("continue inside a loop's continuing block"),
                }
                if let Some(b) = break_if {
                    if self.bool_value(frame, *b)? {
                        break;
                    }
                }
            },
            Statement::Break => return Ok(Flow::Break),
            Statement::Continue => return Ok(Flow::Continue),
            Statement::Return { value } => {
                let v = match value {
                    Some(h) => Some(self.get(frame, *h)?),
                    None => None,
                };
                return Ok(Flow::Return(v));
            }
            Statement::Store { pointer, value } => {
                let p = self.pointer(frame, *pointer)?;
                let v = self.value(frame, *value)?;
                self.write(&p, v)?;
            }
            Statement::Call {
                function,
                arguments,
                result,
            } => {
                let mut args = Vec::with_capacity(arguments.len());
                for &a in arguments {
                    args.push(self.get(frame, a)?);
                }
                let r = self.run(*function, args, frame.depth + 1)?;
                if let Some(res) = result {
                    let Some(r) = r else {
                        bail!(
                            "call to '{}' returned no value",
                            function_name(&self.program.module.functions[*function])
                        );
                    };
                    frame.cache[res.index()] = Some(r);
                }
            }
            other => bail!(
                "unsupported statement {}",
                super::check::statement_name(other)
            ),
        }
        Ok(Flow::Next)
    }

    /// The slot of expression `h`: its emitted value, or (for constants, arguments, local
    /// variable pointers and other pre-emitted kinds) evaluated now.
    fn get(&mut self, frame: &mut Frame<'p>, h: Handle<Expression>) -> Result<Slot> {
        if let Some(s) = &frame.cache[h.index()] {
            return Ok(s.clone());
        }
        match &frame.function.expressions[h] {
            Expression::Load { .. } | Expression::CallResult(_) => {
                bail!(
                    "{} used before it was evaluated",
                    expression_context(frame.function, h)
                )
            }
            // Not cached: only constant-like expressions are reached here, and evaluating
            // them again is cheap and can never observe a stale operand.
            _ => self
                .eval(frame, h)
                .map_err(|e| e.context(expression_context(frame.function, h))),
        }
    }

    fn value(&mut self, frame: &mut Frame<'p>, h: Handle<Expression>) -> Result<Value> {
        match self.get(frame, h)? {
            Slot::Value(v) => Ok(v),
            Slot::Pointer(_) => bail!(
                "{} is a pointer where a value is needed",
                expression_context(frame.function, h)
            ),
            Slot::Global(g) => bail!(
                "{} reads {}, which the reference evaluator does not support",
                expression_context(frame.function, h),
                super::check::global_description(&self.program.module, g)
            ),
        }
    }

    fn bool_value(&mut self, frame: &mut Frame<'p>, h: Handle<Expression>) -> Result<bool> {
        match self.value(frame, h)? {
            Value::Bool(b) => Ok(b),
            other => bail!("condition is {}, not bool", other.describe()),
        }
    }

    fn pointer(&mut self, frame: &mut Frame<'p>, h: Handle<Expression>) -> Result<Pointer> {
        match self.get(frame, h)? {
            Slot::Pointer(p) => Ok(p),
            Slot::Value(v) => bail!(
                "{} is a value ({}) where a pointer is needed",
                expression_context(frame.function, h),
                v.describe()
            ),
            Slot::Global(g) => bail!(
                "{} accesses {}, which the reference evaluator does not support",
                expression_context(frame.function, h),
                super::check::global_description(&self.program.module, g)
            ),
        }
    }

    /// Evaluates expression `h` now (its operands are already evaluated).
    fn eval(&mut self, frame: &mut Frame<'p>, h: Handle<Expression>) -> Result<Slot> {
        let program = self.program;
        let expr = &frame.function.expressions[h];
        Ok(match expr {
            Expression::FunctionArgument(i) => match frame.args.get(*i as usize) {
                Some(s) => s.clone(),
                None => bail!("function argument {i} not passed"),
            },
            Expression::GlobalVariable(g) => {
                if program.module.global_variables[*g].space == naga::AddressSpace::Private {
                    Slot::Pointer(Pointer {
                        root: Root::Private(g.index()),
                        path: Vec::new(),
                    })
                } else {
                    Slot::Global(*g)
                }
            }
            Expression::LocalVariable(lv) => Slot::Pointer(Pointer {
                root: Root::Local {
                    frame: frame.index,
                    local: lv.index(),
                },
                path: Vec::new(),
            }),
            Expression::Load { pointer } => {
                let p = self.pointer(frame, *pointer)?;
                Slot::Value(self.read(&p)?)
            }
            Expression::Access { base, index } => {
                let i = match self.value(frame, *index)? {
                    Value::I32(i) if i >= 0 => i as u32,
                    Value::U32(i) => i,
                    other => bail!("index {} out of range", other.describe()),
                };
                self.access(frame, *base, i)?
            }
            Expression::AccessIndex { base, index } => self.access(frame, *base, *index)?,
            Expression::CallResult(_) => bail!("call result read before the call ran"),
            _ => Slot::Value(pure(
                &program.module,
                &program.global_values,
                expr,
                &mut |op| self.value(frame, op),
            )?),
        })
    }

    fn access(&mut self, frame: &mut Frame<'p>, base: Handle<Expression>, i: u32) -> Result<Slot> {
        Ok(match self.get(frame, base)? {
            Slot::Pointer(mut p) => {
                // Check the index now so a bad store fails where it is written.
                component(&self.read(&p)?, i)?;
                p.path.push(i);
                Slot::Pointer(p)
            }
            Slot::Value(v) => Slot::Value(component(&v, i)?.clone()),
            // Only an address: nothing is read.
            Slot::Global(g) => Slot::Global(g),
        })
    }

    /// The variable `root` points at; a private global gets its initial value on first use.
    fn variable(&mut self, root: Root) -> Result<&mut Value> {
        match root {
            Root::Local { frame, local } => self
                .locals
                .get_mut(frame)
                .and_then(|f| f.get_mut(local))
                .ok_or_else(|| Error::new("dangling pointer")),
            Root::Private(g) => {
                let module = &self.program.module;
                let Some(slot) = self.privates.get_mut(g) else {
                    bail!("dangling pointer");
                };
                if slot.is_none() {
                    let (handle, var) = module
                        .global_variables
                        .iter()
                        .nth(g)
                        .ok_or_else(|| Error::new("dangling pointer"))?;
                    let initial = match var.init {
                        Some(init) => match self.program.global_values.get(init.index()) {
                            Some(Ok(v)) => v.clone(),
                            Some(Err(e)) => return Err(e.clone()),
                            None => bail!("initialiser of a private global missing"),
                        },
                        None => zero_value(module, var.ty).map_err(|what| {
                            Error::new(format!(
                                "{} has unsupported {what}",
                                super::check::global_description(module, handle)
                            ))
                        })?,
                    };
                    *slot = Some(initial);
                }
                slot.as_mut().ok_or_else(|| Error::new("dangling pointer"))
            }
        }
    }

    fn read(&mut self, p: &Pointer) -> Result<Value> {
        let mut v: &Value = self.variable(p.root)?;
        for &i in &p.path {
            v = component(v, i)?;
        }
        Ok(v.clone())
    }

    fn write(&mut self, p: &Pointer, value: Value) -> Result<()> {
        let mut v = self.variable(p.root)?;
        for &i in &p.path {
            v = match v {
                Value::Vector(cs) | Value::Matrix(cs) | Value::Array(cs) | Value::Struct(cs) => {
                    let n = cs.len();
                    cs.get_mut(i as usize)
                        .ok_or_else(|| Error::new(format!("index {i} out of range 0..{n}")))?
                }
                other => bail!("index {i} into {}", other.describe()),
            };
        }
        *v = value;
        Ok(())
    }
}

/// "function 'inner'" or, for a nested call, "function 'inner' (called from 'outer' > 'mid')",
/// eliding the middle of long chains.
fn call_chain(names: &[&str]) -> String {
    let Some((inner, callers)) = names.split_last() else {
        return "function".to_string();
    };
    if callers.is_empty() {
        return format!("function '{inner}'");
    }
    let quote = |ns: &[&str]| {
        ns.iter()
            .map(|n| format!("'{n}'"))
            .collect::<Vec<_>>()
            .join(" > ")
    };
    let chain = if callers.len() <= 6 {
        quote(callers)
    } else {
        format!(
            "{} > ... {} more ... > {}",
            quote(&callers[..3]),
            callers.len() - 6,
            quote(&callers[callers.len() - 3..])
        )
    };
    format!("function '{inner}' (called from {chain})")
}

/// Component `i` of a vector, column `i` of a matrix, element `i` of an array or member `i` of
/// a struct; out of range is an error (WGSL would clamp or return an indeterminate value; the
/// evaluator never guesses).
fn component(v: &Value, i: u32) -> Result<&Value> {
    match v {
        Value::Vector(cs) | Value::Matrix(cs) | Value::Array(cs) | Value::Struct(cs) => {
            match cs.get(i as usize) {
                Some(c) => Ok(c),
                None => bail!("index {i} out of range 0..{}", cs.len()),
            }
        }
        other => bail!("index {i} into {}", other.describe()),
    }
}

/// "expression [7] (Math Pow)" for messages.
fn expression_context(f: &Function, h: Handle<Expression>) -> String {
    let named = f
        .named_expressions
        .get(&h)
        .map(|n| format!(" '{n}'"))
        .unwrap_or_default();
    format!(
        "expression [{}]{named} ({})",
        h.index(),
        super::check::expression_name(&f.expressions[h])
    )
}

/// Evaluates an expression that depends only on its operand values (obtained by `operand`)
/// and module constants: everything but arguments, variables, loads and call results.
fn pure(
    module: &Module,
    globals: &[Result<Value>],
    expr: &Expression,
    operand: &mut dyn FnMut(Handle<Expression>) -> Result<Value>,
) -> Result<Value> {
    let msg = Error::new;
    Ok(match expr {
        Expression::Literal(lit) => match *lit {
            Literal::F32(x) => Value::F32(x),
            Literal::I32(x) => Value::I32(x),
            Literal::U32(x) => Value::U32(x),
            Literal::Bool(b) => Value::Bool(b),
            // Abstract literals only survive in constant declarations; their uses are f32/i32.
            Literal::AbstractFloat(x) => Value::F32(x as f32),
            Literal::AbstractInt(x) => match i32::try_from(x) {
                Ok(x) => Value::I32(x),
                Err(_) => bail!("abstract integer {x} does not fit in i32"),
            },
            other => bail!("unsupported literal {other:?} (only 32-bit and bool are)"),
        },
        Expression::Constant(c) => {
            let constant = &module.constants[*c];
            match globals.get(constant.init.index()) {
                Some(Ok(v)) => v.clone(),
                Some(Err(e)) => {
                    return Err(e.clone().context(format!(
                        "constant '{}'",
                        constant.name.as_deref().unwrap_or("?")
                    )))
                }
                None => bail!("constant used before it is defined"),
            }
        }
        Expression::ZeroValue(ty) => zero_value(module, *ty)
            .map_err(|what| msg(format!("zero value of unsupported {what}")))?,
        Expression::Compose { ty, components } => {
            let mut parts = Vec::with_capacity(components.len());
            for &c in components {
                parts.push(operand(c)?);
            }
            compose(module, *ty, parts)?
        }
        Expression::Access { base, index } => {
            let i = match operand(*index)? {
                Value::I32(i) if i >= 0 => i as u32,
                Value::U32(i) => i,
                other => bail!("index {} out of range", other.describe()),
            };
            component(&operand(*base)?, i)?.clone()
        }
        Expression::AccessIndex { base, index } => component(&operand(*base)?, *index)?.clone(),
        Expression::Splat { size, value } => match operand(*value)? {
            s @ (Value::F32(_) | Value::I32(_) | Value::U32(_) | Value::Bool(_)) => {
                Value::Vector(vec![s; *size as usize])
            }
            other => bail!("splat of {}", other.describe()),
        },
        Expression::Swizzle {
            size,
            vector,
            pattern,
        } => {
            let v = operand(*vector)?;
            let mut out = Vec::with_capacity(*size as usize);
            for p in &pattern[..*size as usize] {
                out.push(component(&v, *p as u32)?.clone());
            }
            Value::Vector(out)
        }
        Expression::Unary { op, expr } => math::unary(*op, &operand(*expr)?).map_err(msg)?,
        Expression::Binary { op, left, right } => {
            let (a, b) = (operand(*left)?, operand(*right)?);
            math::binary(*op, &a, &b).map_err(msg)?
        }
        Expression::Select {
            condition,
            accept,
            reject,
        } => {
            let (c, a, r) = (operand(*condition)?, operand(*accept)?, operand(*reject)?);
            math::select(&c, &a, &r).map_err(msg)?
        }
        Expression::Relational { fun, argument } => {
            math::relational(*fun, &operand(*argument)?).map_err(msg)?
        }
        Expression::Math {
            fun,
            arg,
            arg1,
            arg2,
            arg3,
        } => {
            let mut args = vec![operand(*arg)?];
            for a in [arg1, arg2, arg3].into_iter().flatten() {
                args.push(operand(*a)?);
            }
            let refs: Vec<&Value> = args.iter().collect();
            math::math(*fun, &refs).map_err(msg)?
        }
        Expression::As { expr, target } => {
            math::convert(&operand(*expr)?, target.kind, target.width).map_err(msg)?
        }
        Expression::Bitcast { expr, ty } => {
            let kind = match &module.types[*ty].inner {
                TypeInner::Scalar(s) | TypeInner::Vector { scalar: s, .. } if s.width == 4 => {
                    s.kind
                }
                other => bail!(
                    "bitcast to unsupported type {}",
                    super::value::inner_name(module, other)
                ),
            };
            math::bitcast(&operand(*expr)?, kind).map_err(msg)?
        }
        other => bail!("unsupported {}", super::check::expression_name(other)),
    })
}

/// A vector (flattened from scalars and vectors), matrix (from columns), array or struct of
/// type `ty` from its evaluated parts.
fn compose(module: &Module, ty: Handle<naga::Type>, parts: Vec<Value>) -> Result<Value> {
    Ok(match &module.types[ty].inner {
        TypeInner::Vector { size, .. } => {
            let mut flat = Vec::with_capacity(*size as usize);
            for p in parts {
                match p {
                    Value::Vector(cs) => flat.extend(cs),
                    Value::Struct(_) => bail!("vector composed from a struct"),
                    s => flat.push(s),
                }
            }
            if flat.len() != *size as usize {
                bail!("vec{} composed from {} components", *size as u8, flat.len());
            }
            Value::Vector(flat)
        }
        // Matrices are composed from their column vectors.
        TypeInner::Matrix { columns, rows, .. } => {
            let ok = parts.len() == *columns as usize
                && parts
                    .iter()
                    .all(|p| matches!(p, Value::Vector(cs) if cs.len() == *rows as usize));
            if !ok {
                bail!(
                    "mat{}x{} composed from {} parts that are not all vec{} columns",
                    *columns as u8,
                    *rows as u8,
                    parts.len(),
                    *rows as u8
                );
            }
            Value::Matrix(parts)
        }
        TypeInner::Array { .. } => Value::Array(parts),
        TypeInner::Struct { .. } => Value::Struct(parts),
        other => bail!(
            "compose of unsupported type {}",
            super::value::inner_name(module, other)
        ),
    })
}
