"""suspctl.docstrings.fill_doc: a shared numpydoc block lands indented where its
placeholder line stands, and a misspelt or missing placeholder is an error."""

import inspect

import pytest

from suspctl.docstrings import fill_doc

BLOCK = """
    x : float
        Height [m].
    """


def test_block_replaces_its_line_at_the_line_indent():
    @fill_doc(x=BLOCK)
    def f(x):
        """Summary.

        Parameters
        ----------
        {x}
        """

    assert inspect.getdoc(f) == "Summary.\n\nParameters\n----------\nx : float\n    Height [m]."


def test_unknown_or_absent_placeholder_is_an_error():
    with pytest.raises(ValueError, match="unknown shared block 'y'"):
        @fill_doc(x=BLOCK)
        def f():
            """Summary.

            {y}
            """
    with pytest.raises(ValueError, match="no shared block"):
        @fill_doc(x=BLOCK)
        def g():
            """Summary only."""
