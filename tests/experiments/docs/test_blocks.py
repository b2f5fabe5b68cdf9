"""Finding what a page typed by hand, outside its generated parts and code blocks."""

from experiments.docs.blocks import typed_figures

PAGE = """# Speed

The env is fast.

<!-- generated: speed -->
| env | µs |
|---|---:|
| ours | 1.34 |
<!-- end generated -->

```sh
python benchmarks/vector_env.py --worlds 1 64
```

Then it took 3.1 s, and `--robots 64` too.
"""


def test_typed_figures_finds_the_lines_with_digits_outside_generated_parts_and_code():
    assert typed_figures(PAGE) == ["Then it took 3.1 s, and `--robots 64` too."]


def test_a_page_without_typed_figures_has_none():
    page = PAGE.replace("Then it took 3.1 s, and `--robots 64` too.", "Then it was quick.")
    assert typed_figures(page) == []


def test_a_figure_in_a_heading_or_a_generated_name_is_typed_too():
    assert typed_figures("## Twice as fast (2×)\n") == ["## Twice as fast (2×)"]
    assert typed_figures("<!-- generated: part2 -->\n<!-- end generated -->\n") == []
    assert typed_figures("<!-- generated: part2 -->\nunclosed\n") == ["<!-- generated: part2 -->"]
