# Turn a text file into a C source defining `const char SYMBOL[]` and
# `const size_t SYMBOL_len`, regenerated whenever the text changes.
function(parke_embed_text out_var input symbol)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${symbol}.c)
  add_custom_command(OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -DIN=${input} -DOUT=${out} -DSYM=${symbol}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
      DEPENDS ${input} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake VERBATIM)
  set(${out_var} ${out} PARENT_SCOPE)
endfunction()

# The built-in generic head model is compiled in from the same text file that
# docs/model-format.md describes and parke_model_parse() reads.
set(model_txt ${CMAKE_CURRENT_SOURCE_DIR}/models/parke-head.pmodel)
if(EXISTS ${model_txt})
  parke_embed_text(model_c ${model_txt} parke_builtin_model_text)
  set(PARKE_EXTRA_SRC_common ${model_c})
endif()
parke_folder(common LIBS m)
