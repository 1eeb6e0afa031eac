# raven_f16: the F-16 time-delay benchmark (thesis 4.2.3) and its delay
# margins, on the control library alone. See worlds/f16/RESULTS.md.
add_library(raven_f16 STATIC f16.cpp f16_margin.cpp)
raven_library(raven_f16 PRIVATE_HEADERS search.h)
target_link_libraries(raven_f16 PUBLIC raven_controllers
                      PRIVATE NLopt::nlopt nlohmann_json::nlohmann_json)
