"""How the rules are compiled: :func:`rule`, numba's ``njit`` for functions of a robot's step.

numba compiles a function once per combination of argument types, and a constant
argument (a label, a turn) has a type of its own, its literal value: the rules pass
constants everywhere, so most of them would be compiled several times over. A
:func:`rule` is compiled for the plain types of its arguments only. Rules allocate
nothing, so they run without reference counting (``_nrt=False``): counting the
references of the array views they pass one another would cost more than the rules.
So a rule returns no arrays (an uncounted view handed to counting code would be
released by it): one that does is refused as it compiles, unless it is ``inline``,
compiled into each caller under the caller's counting.
Under ``NUMBA_DISABLE_JIT=1`` a rule is the plain Python function.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
from numba.core import cgutils, types
from numba.core.extending import lower_getattr_generic, models, register_model, typeof_impl
from numba.core.imputils import lower_constant
from numba.core.registry import CPUDispatcher
from numba.core.typing.templates import AttributeTemplate, infer_getattr


class RuleDispatcher(CPUDispatcher):
    """A dispatcher that types calls from compiled code without literal values, and runs
    the plain Python function when called from Python (a rule has no CPython entry
    point; calling one from Python is a test, a debugger, or a baseline's helper)."""

    def get_call_template(self, args: Any, kws: Any) -> Any:
        args = tuple(types.unliteral(a) for a in args)
        kws = {name: types.unliteral(value) for name, value in kws.items()}
        return super().get_call_template(args, kws)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self.py_func(*args, **kwargs)

    def add_overload(self, cres: Any) -> None:
        # A rule runs without reference counting: an array it returned would reach its
        # caller uncounted, and a counting caller would release it (the store's memory).
        returned = cres.signature.return_type
        if cres.target_context.data_model_manager[returned].contains_nrt_meminfo():
            raise TypeError(
                f"rule {self.py_func.__qualname__} returns {returned}, which holds arrays: "
                "a rule runs without reference counting, so it returns no arrays; "
                "give it @rule(inline=True) to compile it into its callers"
            )
        super().add_overload(cres)


def rule(function: Callable[..., Any] | None = None, *, inline: bool = False) -> Any:
    """Compile ``function`` as a rule (module docstring); ``inline``: into its callers, for
    a rule called from one place (it then costs no compilation of its own)."""
    if function is None:
        return lambda f: rule(f, inline=inline)
    if numba.config.DISABLE_JIT:
        return function
    options = {
        "nopython": True, "nogil": True, "_nrt": False,
        "no_cpython_wrapper": True, "no_cfunc_wrapper": True,
    }  # fmt: skip
    if inline:
        options["inline"] = "always"
    return RuleDispatcher(py_func=function, locals={}, targetoptions=options)


class Hooks:
    """The points of a ruleset where a robot's rules call a replaceable function: a named
    set of rules, passed to the rules that call them (``h.explore(h, ...)``).

    Compiled code calls a hook directly, as it calls any other rule: the set is a type
    with no value at run time, so replacing a hook (:meth:`replace`) compiles the rules
    that call it anew, and costs nothing per call.

    Args:
        **functions: Each hook's name and its compiled function.
    """

    def __init__(self, **functions: Any) -> None:
        for name, function in functions.items():
            if not (numba.config.DISABLE_JIT or isinstance(function, CPUDispatcher)):
                raise TypeError(
                    f"hook {name}: {function!r} is not a compiled function (decorate it "
                    "with @rule or @numba.njit)"
                )
        self._functions = dict(functions)

    def __getattr__(self, name: str) -> Any:
        functions = self.__dict__.get("_functions", {})
        if name in functions:
            return functions[name]
        raise AttributeError(f"no hook {name!r}; hooks: {', '.join(functions)}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._functions)

    def functions(self) -> tuple[Any, ...]:
        """The hooks' functions, in order."""
        return tuple(self._functions.values())

    compiled_functions = functions  # what stigmergy.jit_cache follows

    def replace(self, **changes: Any) -> Hooks:
        """A copy with the hooks ``changes`` names replaced (each must exist)."""
        unknown = sorted(set(changes) - set(self._functions))
        if unknown:
            raise ValueError(f"no hook {', '.join(unknown)}; hooks: {', '.join(self._functions)}")
        return Hooks(**{**self._functions, **changes})

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Hooks) and other._functions == self._functions

    def __hash__(self) -> int:
        return hash(tuple(self._functions.items()))

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={getattr(v, '__name__', v)}" for k, v in self._functions.items())
        return f"Hooks({inner})"


class HooksType(types.Type):
    """The numba type of a :class:`Hooks`: its names and the dispatcher type of each."""

    def __init__(self, names: tuple[str, ...], functions: tuple[Any, ...]) -> None:
        self.names, self.functions = names, functions
        pairs = zip(names, functions, strict=True)
        inner = ", ".join(f"{n}={f.py_func.__qualname__}" for n, f in pairs)
        super().__init__(name=f"Hooks({inner})")

    @property
    def key(self) -> Any:
        return self.names, self.functions

    def member_type(self, name: str) -> Any:
        return types.Dispatcher(self.functions[self.names.index(name)])


@typeof_impl.register(Hooks)
def _typeof_hooks(value: Hooks, context: Any) -> HooksType:
    return HooksType(value.names, value.functions())


@register_model(HooksType)
class _HooksModel(models.StructModel):
    def __init__(self, dmm: Any, fe_type: HooksType) -> None:
        super().__init__(dmm, fe_type, [])


@lower_constant(HooksType)
def _hooks_constant(context: Any, builder: Any, typ: HooksType, value: Hooks) -> Any:
    return cgutils.create_struct_proxy(typ)(context, builder)._getvalue()


@infer_getattr
class _HooksAttribute(AttributeTemplate):
    key = HooksType

    def generic_resolve(self, typ: HooksType, attr: str) -> Any:
        if attr in typ.names:
            return typ.member_type(attr)
        return None


@lower_getattr_generic(HooksType)
def _hooks_getattr(context: Any, builder: Any, typ: HooksType, value: Any, attr: str) -> Any:
    # A call of a hook is resolved from its type, like any call of a compiled function:
    # the value is never read.
    return cgutils.get_null_value(context.get_value_type(typ.member_type(attr)))
