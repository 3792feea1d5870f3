# The documentation site: the pages under docs/ and an API reference rendered from the
# docstrings (docs/api/, mkdocstrings' Python handler). Build it with warnings as errors:
#   python -m mkdocs build --strict
# tests/test_docs_build.py runs that build, so a broken link or anchor, a docstring section that
# does not parse or an Args entry naming no parameter fails the test suite; the same test fails
# on a public object without a docstring and on a docstring reference that names nothing.
#
# No `nav`: mkdocs lists every page under docs/ by itself, so a page added or renamed there
# needs no edit here.
site_name: VFTS skills
site_description: Visual force/torque sensing and force-guarded skills for the Hello Robot Stretch.
docs_dir: docs
theme:
  name: mkdocs

# The griffe extension beside the API pages is read by mkdocstrings, not published.
exclude_docs: |
  /api/*.py
  __pycache__/

validation:
  # A nav entry, a link or an anchor that points at nothing fails the strict build.
  nav:
    omitted_files: info
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: info
    unrecognized_links: info

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          # The packages are read from this tree (static analysis, nothing is imported), so the
          # reference needs neither torch nor stretch_body.
          paths: [.]
          load_external_modules: false
          options:
            # The docstrings' Sphinx roles (:class:`X`) as links: docs/api/sphinx_roles.py.
            extensions:
              - docs/api/sphinx_roles.py:SphinxRoles
            docstring_style: google
            docstring_options:
              # An Args entry naming no parameter, or a parameter with no type, is a warning.
              warn_unknown_params: true
              warn_missing_types: true
            # A public member without a docstring is still listed, so the gap shows;
            # tests/test_docs_build.py fails on it (griffe has no warning for it).
            show_if_no_docstring: true
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            show_source: false
            show_bases: true
            show_submodules: false
            # Private names, and the dunders that say nothing to a caller; the protocol ones
            # (__call__, __enter__, __len__, ...) stay.
            filters:
              - "!^_[^_]"
              - "!^__(all|post_init|repr|str|init_subclass)__$"
