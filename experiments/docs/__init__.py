"""The documentation's generated parts: tables written from the code's own tables, and
results and benchmark figures written from the stored runs that back them.

A Markdown page holds a generated part between two comments::

    <!-- generated: NAME -->
    ...written by the generator, never by hand...
    <!-- end generated -->

``stigmergy docs`` rewrites every such part of ``README.md``, ``BENCHMARKS.md`` and
``docs/``;
``stigmergy docs --check`` says which pages differ from what their sources give.
"""
