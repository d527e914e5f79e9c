"""Docstring sections shared by several functions, written once.

A docstring names a shared block by a line that holds only ``{name}``;
:func:`fill_doc` replaces that line by the block, indented as the line was.  So two
functions that take the same parameters document them in one place and both still
carry the whole numpydoc text (``help()``, Sphinx and the docstring test read it).
"""

from __future__ import annotations

import re
import textwrap

__all__ = ["fill_doc"]

_PLACEHOLDER = re.compile(r"^(?P<indent>[ \t]*)\{(?P<name>\w+)\}[ \t]*$", re.MULTILINE)


def fill_doc(**parts: str):
    """Decorator: put the shared blocks ``parts`` into a function's or class's docstring.

    Parameters
    ----------
    **parts : str
        Block by name; the docstring line ``{name}`` becomes the block (dedented, then
        indented as that line).  A docstring need not use every block.

    Returns
    -------
    callable
        The decorator; it sets ``obj.__doc__`` and returns ``obj``.

    Raises
    ------
    ValueError
        The docstring names a block that ``parts`` lacks, or names none at all (a
        stripped docstring, ``python -OO``, is left as it is).
    """
    blocks = {k: textwrap.dedent(v).strip("\n") for k, v in parts.items()}

    def fill(obj):
        if obj.__doc__ is None:  # docstrings stripped (python -OO): nothing to fill
            return obj
        names = [m.group("name") for m in _PLACEHOLDER.finditer(obj.__doc__)]
        lacking = [n for n in names if n not in blocks]
        if lacking or not names:
            raise ValueError(f"{obj.__qualname__}'s docstring names "
                             + (f"the unknown shared block {lacking[0]!r}" if lacking
                                else "no shared block")
                             + f"; the blocks are {sorted(blocks)}")
        obj.__doc__ = _PLACEHOLDER.sub(
            lambda m: textwrap.indent(blocks[m.group("name")], m.group("indent")), obj.__doc__)
        return obj

    return fill
