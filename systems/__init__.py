"""The system files, installed as the package data ``synthant.systems``.

Nothing to import: this file only makes the folder a package, so that the installed
``synthant.paper`` finds the experiments' YAML files (and the files they include) with
:func:`importlib.resources.files`, in a wheel as in an editable install.
"""
