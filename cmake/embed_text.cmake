# Writes a C++ source defining echotwin::core::embedded_default_scene_json() from the file IN.
file(READ ${IN} content)
set(delim "echotwin_scene")
file(WRITE ${OUT}.tmp "// Generated from scenes/default.json; do not edit.\n#include \"core/scene/scene.hpp\"\nnamespace echotwin::core {\nconst char* embedded_default_scene_json() {\n  return R\"${delim}(${content})${delim}\";\n}\n}  // namespace echotwin::core\n")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
