// The one DOM helper every module of the page uses: an element of index.html by its id.
export const $ = (id) => document.getElementById(id);
