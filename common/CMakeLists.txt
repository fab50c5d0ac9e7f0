# The built-in generic head model is compiled in from the same text file that
# docs/model-format.md describes and parke_model_parse() reads.
set(model_txt ${CMAKE_CURRENT_SOURCE_DIR}/models/parke-head.pmodel)
if(EXISTS ${model_txt})
  parke_embed_text(model_c ${model_txt} parke_builtin_model_text)
  set(PARKE_EXTRA_SRC_common ${model_c})
endif()
parke_folder(common LIBS m)
