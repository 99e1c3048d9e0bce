"""One module (or package) per formulation, each registering its method (meicp.registry).

Importing this package imports every public module in it, in the order of their names, and so
registers every method in that order (the order of ``meicp.methods()`` and of the README's
table): a new formulation is one new module here and nothing else in the package.
"""
import importlib
import pkgutil

for _module in sorted(m.name for m in pkgutil.iter_modules(__path__)):
    if not _module.startswith("_"):        # a module shared by methods registers none
        importlib.import_module(f"{__name__}.{_module}")
