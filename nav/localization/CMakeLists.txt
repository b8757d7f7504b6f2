# nav/localization: visual vocabulary (hierarchical k-means), tf-idf inverted file, the paper's
# acceptance rule over an exactly matched shortlist; map_index ties it to the SQLite store.
add_library(omninav_localization
  acceptance.cpp
  bow_index.cpp
  localizer.cpp
  map_index.cpp
  vocabulary.cpp
)
target_include_directories(omninav_localization PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omninav_localization PUBLIC omninav_vision omninav_storage
  omninav_opencv_vision)
omninav_target_defaults(omninav_localization)
