# Included right after llama.cpp's project() while pip builds llama-cpp-python (scripts/setup
# local-llm passes it as CMAKE_PROJECT_llama.cpp_INCLUDE). llama-cpp-python forces llama.cpp's
# `common` library on (a cache variable set with FORCE) although its Python package never loads
# it; a normal variable hides that cache entry, so `common` (and cpp-httplib, which only it uses)
# is neither compiled nor installed: about a third of the build's compile steps.
set(LLAMA_BUILD_COMMON OFF)
