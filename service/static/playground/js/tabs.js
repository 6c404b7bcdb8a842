// Tabs in the WAI-ARIA tabs pattern, built from a list of views: one
// role=tab button per view in the tablist, each controlling the role=tabpanel
// whose id is the view's. Arrow keys, Home and End move the focus and select
// (automatic activation); the selected view is also the URL's #hash.

import { el } from "./format.js";

/**
 * @param {HTMLElement} tablist  The role=tablist element (emptied).
 * @param {Array<{id: string, label: string}>} views  In tab order; each id is a section's id.
 */
export function setupTabs(tablist, views) {
  const tabs = views.map((view) => {
    const panel = document.getElementById(view.id);
    const tab = el("button", {
      type: "button", role: "tab", id: `tab-${view.id}`, textContent: view.label,
      "data-view": view.id, "aria-controls": view.id, "aria-selected": "false",
    });
    panel.setAttribute("role", "tabpanel");
    panel.setAttribute("aria-labelledby", tab.id);
    panel.tabIndex = 0;
    tab.addEventListener("click", () => select(view.id));
    tab.addEventListener("keydown", (event) => {
      const i = tabs.indexOf(tab);
      const next = { ArrowRight: i + 1, ArrowLeft: i - 1, Home: 0, End: tabs.length - 1 }[event.key];
      if (next === undefined) return;
      event.preventDefault();
      const target = tabs[(next + tabs.length) % tabs.length];
      target.focus();
      select(target.dataset.view);
    });
    return tab;
  });
  tablist.replaceChildren(...tabs);

  function show(current) {
    for (const tab of tabs) {
      const selected = tab.dataset.view === current;
      tab.setAttribute("aria-selected", String(selected));
      tab.tabIndex = selected ? 0 : -1; // one tab stop for the whole tablist
      document.getElementById(tab.dataset.view).hidden = !selected;
    }
    document.body.dataset.currentView = current;
  }

  function select(id) {
    if (location.hash !== `#${id}`) history.replaceState(null, "", `#${id}`);
    show(id);
  }

  const fromHash = () => {
    const wanted = location.hash.slice(1);
    show(views.some((view) => view.id === wanted) ? wanted : views[0].id);
  };
  window.addEventListener("hashchange", fromHash);
  fromHash();
}
