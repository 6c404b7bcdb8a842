// The v1 API over fetch. Every call returns the parsed JSON body or throws an
// ApiError that carries the problem+json (its `detail` and `errors[].loc`).

const ROOT = document.documentElement.dataset.root || "";

export class ApiError extends Error {
  constructor(problem) {
    super(problem.detail || problem.title || "Request failed");
    this.problem = problem;
    this.status = problem.status;
    this.errors = Array.isArray(problem.errors) && problem.errors.length
      ? problem.errors
      : [{ loc: [], message: this.message }];
  }
}

async function request(method, path, body) {
  let response;
  try {
    response = await fetch(ROOT + path, {
      method,
      headers: body === undefined ? {} : { "Content-Type": "application/json" },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (error) {
    throw new ApiError({ title: "Network error", detail: `Expected the service to answer, got ${error.message}` });
  }
  const text = await response.text();
  let json;
  try {
    json = JSON.parse(text);
  } catch {
    throw new ApiError({ status: response.status, detail: `Expected JSON from ${path}, got HTTP ${response.status}` });
  }
  if (!response.ok) throw new ApiError(json);
  return json;
}

export const getJson = (path) => request("GET", path);
export const postJson = (path, body) => request("POST", path, body);

/** POST /v1/convert: `rotation` to the `to` format and conventions. */
export const convert = (rotation, to) => postJson("/v1/convert", { rotation, to });

/**
 * POST /v1/convert-many: `rotation` to every target of `targets` in one request. Resolves to
 * {results: [{rotation, warnings, problem}], warnings}; a target's problem is in its result.
 */
export const convertMany = (rotation, targets) => postJson("/v1/convert-many", { rotation, to: targets });

/**
 * Run `task` for the newest call only: a call made while an older one is in
 * flight makes the older one's result be dropped (the promise resolves to
 * undefined). Keeps live views from flickering back to stale answers.
 */
export function latestOnly(task) {
  let generation = 0;
  return async (...args) => {
    const mine = ++generation;
    try {
      const result = await task(...args);
      return mine === generation ? { result } : undefined;
    } catch (error) {
      if (mine !== generation) return undefined;
      throw error;
    }
  };
}
